// Calibration files: every input goes through the four readers, EuRoC sensor.yaml (camera,
// IMU) and Kalibr camchain / imu YAML, so the fixtures' files are seeds as they are.
#include "fuzz/fuzz_common.hpp"
#include "gvio/core/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = gvio::fuzz::writeInput(data, size, "calib.yaml");
  try {
    gvio::SE3 T;
    double rate = 0;
    (void)gvio::readEurocCameraYaml(path, &T, &rate);
  } catch (const std::exception&) {
  }
  try {
    (void)gvio::readEurocImuYaml(path);
  } catch (const std::exception&) {
  }
  try {
    const gvio::StereoCalibration s = gvio::readKalibrCamchain(path);
    (void)s.T_c1_c0();
  } catch (const std::exception&) {
  }
  try {
    (void)gvio::readKalibrImu(path);
  } catch (const std::exception&) {
  }
  return 0;
}
