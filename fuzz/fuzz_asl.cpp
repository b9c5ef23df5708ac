// An EuRoC/ASL folder: the input holds cam0's, cam1's and imu0's data.csv and the ground
// truth's (parts separated by lines "----"); the sensor.yaml files (EuRoC's rig) and two
// 752x480 images, a.png and b.png, are always there. The reader is opened and up to 400
// events are read, as `gvio run` does.
#include <opencv2/imgcodecs.hpp>

#include "fuzz/fuzz_common.hpp"
#include "gvio/core/calibration.hpp"
#include "gvio/io/euroc_reader.hpp"

namespace {
const std::string& aslDir() {
  static const std::string dir = [] {
    const std::string d = gvio::fuzz::scratchDir() + "/asl";
    const std::string m = d + "/mav0";
    const gvio::RigCalibration rig = gvio::eurocRig();
    for (int i = 0; i < 2; ++i) {
      const std::string cam = m + "/cam" + std::to_string(i);
      std::filesystem::create_directories(cam + "/data");
      gvio::writeEurocCameraYaml(cam + "/sensor.yaml", rig.stereo.camera(i), rig.stereo.T_b_c(i),
                                 rig.stereo.rate_hz(), "fuzz");
      cv::Mat img(480, 752, CV_8UC1);
      cv::randu(img, 0, 255);
      cv::imwrite(cam + "/data/a.png", img);
      cv::imwrite(cam + "/data/b.png", img);
    }
    std::filesystem::create_directories(m + "/imu0");
    gvio::writeEurocImuYaml(m + "/imu0/sensor.yaml", rig.imu);
    return d;
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string m = aslDir() + "/mav0";
  const auto parts = gvio::fuzz::splitParts(data, size, 4);
  gvio::fuzz::writeBytes(m + "/cam0/data.csv", parts[0].data(), parts[0].size());
  gvio::fuzz::writeBytes(m + "/cam1/data.csv", parts[1].data(), parts[1].size());
  gvio::fuzz::writeBytes(m + "/imu0/data.csv", parts[2].data(), parts[2].size());
  const std::string gt = m + "/state_groundtruth_estimate0/data.csv";
  if (parts[3].empty()) std::filesystem::remove(gt);
  else gvio::fuzz::writeBytes(gt, parts[3].data(), parts[3].size());
  try {
    gvio::EurocReader reader(aslDir());
    gvio::DatasetEvent ev;
    for (int i = 0; i < 400 && reader.next(&ev); ++i) {
    }
    (void)reader.warnings();
  } catch (const std::exception&) {
  }
  return 0;
}
