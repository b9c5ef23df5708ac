#include "gvio/io/dataset_open.hpp"

#include <filesystem>
#include <stdexcept>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/fourseasons_reader.hpp"
#include "gvio/io/rosbag_io.hpp"

namespace gvio {

namespace fs = std::filesystem;

namespace {

fs::path mav0Of(const fs::path& p) {
  if (fs::is_directory(p / "mav0")) return p / "mav0";
  if (fs::is_directory(p / "cam0") && fs::is_directory(p / "imu0")) return p;
  return {};
}

}  // namespace

std::string resolveConfigPath(const std::string& p, const std::string& config_dir,
                              const std::string& key) {
  if (p.empty()) return "";
  if (fs::exists(p)) return p;
  if (!config_dir.empty() && fs::path(p).is_relative() && fs::exists(fs::path(config_dir) / p))
    return (fs::path(config_dir) / p).string();
  throw std::runtime_error(p + ": not found (" + key +
                           (config_dir.empty() ? "" : "; also tried in " + config_dir) + ")");
}

ImuCalibration imuCalibrationFor(const DatasetConfig& cfg, const std::string& config_dir,
                                 const std::vector<std::string>& beside) {
  ImuCalibration imu;
  std::string path = resolveConfigPath(cfg.imu_calibration, config_dir, "dataset.imu_calibration");
  if (path.empty()) {
    for (const auto& b : beside)
      if (fs::is_regular_file(b)) {
        path = b;
        break;
      }
  }
  if (!path.empty()) imu = readKalibrImu(path);
  applyImuNoise(cfg, &imu);
  return imu;
}

std::string detectDatasetFormat(const std::string& path) {
  const fs::path p(path);
  if (!fs::exists(p)) throw std::runtime_error(path + ": dataset not found");
  if (fs::is_regular_file(p)) {
    if (p.extension() == ".bag") return "rosbag";
    throw std::runtime_error(path +
                             ": a file that is not a .bag; datasets are ASL folders (EuRoC, "
                             "TUM-VI), 4Seasons recording folders or ROS 1 .bag files");
  }
  if ((fs::is_regular_file(p / "times.txt") ||
       fs::is_regular_file(p / "undistorted_images" / "times.txt")) &&
      (fs::is_directory(p / "undistorted_images") || fs::is_directory(p / "distorted_images")))
    return "4seasons";
  const fs::path mav0 = mav0Of(p);
  if (!mav0.empty()) {
    if (!fs::is_directory(mav0 / "state_groundtruth_estimate0") &&
        (fs::is_directory(mav0 / "mocap0") || !fs::is_regular_file(mav0 / "cam0" / "sensor.yaml")))
      return "tumvi";
    return "euroc";
  }
  // A folder holding exactly one bag.
  std::string bag;
  int bags = 0;
  for (const auto& e : fs::directory_iterator(p))
    if (e.is_regular_file() && e.path().extension() == ".bag") bag = e.path().string(), ++bags;
  if (bags == 1) return "rosbag";
  throw std::runtime_error(path +
                           ": not a dataset gvio knows (no mav0/ for EuRoC/TUM-VI, no "
                           "times.txt + undistorted_images/ for 4Seasons, no single .bag)");
}

std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetConfig& cfg,
                                           const std::string& config_dir) {
  const std::string format = cfg.format == "auto" ? detectDatasetFormat(path) : cfg.format;
  const std::string calib = resolveConfigPath(cfg.calibration, config_dir, "dataset.calibration");
  if (format == "euroc" || format == "tumvi") {
    EurocReaderOptions o;
    o.stereo_tolerance_s = cfg.stereo_tolerance_s;
    const fs::path mav0 = mav0Of(path);
    if (format == "tumvi" || !calib.empty()) {
      // TUM-VI: a Kalibr camchain, given or found in the sequence (dso/camchain.yaml), else
      // EuRoC-style sensor.yaml files if the export has them.
      std::string chain = calib;
      const fs::path seq = mav0.empty() ? fs::path(path) : mav0.parent_path();
      for (const fs::path& c : {seq / "dso" / "camchain.yaml", seq / "camchain.yaml"})
        if (chain.empty() && fs::is_regular_file(c)) chain = c.string();
      if (!chain.empty()) {
        RigCalibration rig;
        rig.stereo = readKalibrCamchain(chain);
        rig.imu = imuCalibrationFor(cfg, config_dir, {(seq / "dso" / "imu_config.yaml").string(), (seq / "imu.yaml").string()});
        rig.stereo = StereoCalibration(rig.stereo.cameraPtr(0), rig.stereo.cameraPtr(1), rig.stereo.T_b_c(0),
                                       rig.stereo.T_b_c(1), 20.0);
        o.calibration = rig;
      } else if (mav0.empty() || !fs::is_regular_file(mav0 / "cam0" / "sensor.yaml")) {
        throw std::runtime_error(path + ": TUM-VI calibration not found: the exported sequences carry "
                                 "none; use --config configs/tumvi.yaml (512x512 Kalibr camchain) "
                                 "or set dataset.calibration=<camchain.yaml>");
      }
    }
    auto r = std::make_unique<EurocReader>(path, o);
    if (!o.calibration) {
      ImuCalibration imu = r->calibration().imu;
      applyImuNoise(cfg, &imu);
      if (imu.gyro_noise_density != r->calibration().imu.gyro_noise_density ||
          imu.accel_noise_density != r->calibration().imu.accel_noise_density ||
          imu.gyro_random_walk != r->calibration().imu.gyro_random_walk ||
          imu.accel_random_walk != r->calibration().imu.accel_random_walk) {
        EurocReaderOptions o2 = o;
        RigCalibration rig = r->calibration();
        rig.imu = imu;
        o2.calibration = rig;
        r = std::make_unique<EurocReader>(path, o2);
      }
    }
    return r;
  }
  if (format == "4seasons") {
    FourSeasonsOptions o;
    o.calibration_dir = calib;
    o.distorted = cfg.fourseasons_images == "distorted";
    o.stereo_tolerance_s = cfg.stereo_tolerance_s;
    o.imu = imuCalibrationFor(cfg, config_dir, {});
    return std::make_unique<FourSeasonsReader>(path, o);
  }
  if (format == "rosbag") {
    fs::path bag(path);
    if (fs::is_directory(bag)) {
      for (const auto& e : fs::directory_iterator(bag))
        if (e.is_regular_file() && e.path().extension() == ".bag") bag = e.path();
    }
    std::string chain = calib;
    const fs::path beside = bag.parent_path();
    for (const fs::path& c : {fs::path(bag.string() + ".camchain.yaml"), beside / "camchain.yaml"})
      if (chain.empty() && fs::is_regular_file(c)) chain = c.string();
    if (chain.empty()) {
      throw std::runtime_error(bag.string() + ": a ROS bag carries no calibration: set dataset.calibration "
                               "to a Kalibr camchain (configs/viode.yaml does for VIODE), or put "
                               "camchain.yaml beside the bag");
    }
    RigCalibration rig;
    rig.stereo = readKalibrCamchain(chain);
    rig.imu = imuCalibrationFor(cfg, config_dir, {bag.string() + ".imu.yaml", (beside / "imu.yaml").string()});
    RosbagReaderOptions o;
    o.cam0_topic = cfg.cam0_topic;
    o.cam1_topic = cfg.cam1_topic;
    o.imu_topic = cfg.imu_topic;
    o.gt_topic = cfg.gt_topic;
    o.stereo_tolerance_s = cfg.stereo_tolerance_s;
    return std::make_unique<RosbagReader>(bag.string(), rig, o);
  }
  throw std::runtime_error("dataset.format '" + format + "' is not one of euroc, tumvi, 4seasons, rosbag");
}

}  // namespace gvio
