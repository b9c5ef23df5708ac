#pragma once
// Opens any supported dataset from a path: EuRoC/ASL, TUM-VI (exported ASL layout),
// 4Seasons recordings, ROS 1 bags (VIODE and other stereo+IMU bags), and resolves the
// calibration each needs (see DatasetConfig and docs/datasets.md).
#include <memory>
#include <string>
#include <vector>

#include "gvio/io/dataset.hpp"
#include "gvio/io/dataset_config.hpp"

namespace gvio {

// "euroc" | "tumvi" | "4seasons" | "rosbag". Throws std::runtime_error saying what the path
// holds and which layouts are understood.
std::string detectDatasetFormat(const std::string& path);

// A path from the configuration (`key` names it in the error): as given when it exists, else
// relative to `config_dir` (the presets' folder); "" stays "". Throws std::runtime_error
// naming the path, the key and the folder tried.
std::string resolveConfigPath(const std::string& p, const std::string& config_dir,
                              const std::string& key);
// The IMU calibration of cfg: dataset.imu_calibration (resolved as above), else the first of
// `beside` that exists (Kalibr imu.yaml), else gvio's defaults; the dataset.imu_* values
// replace the noise (applyImuNoise).
ImuCalibration imuCalibrationFor(const DatasetConfig& cfg, const std::string& config_dir,
                                 const std::vector<std::string>& beside);

// cfg.format "auto" detects. Relative calibration paths are tried as given, then against
// `config_dir` (the presets' folder). Throws std::runtime_error naming what is missing.
std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetConfig& cfg,
                                           const std::string& config_dir = "");

}  // namespace gvio
