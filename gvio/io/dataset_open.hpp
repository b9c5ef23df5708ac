#pragma once
// Opens any supported dataset from a path: EuRoC/ASL, TUM-VI (exported ASL layout),
// 4Seasons recordings, ROS 1 bags (VIODE and other stereo+IMU bags), and resolves the
// calibration each needs (see DatasetConfig and docs/datasets.md).
#include <memory>
#include <string>

#include "gvio/io/dataset.hpp"
#include "gvio/io/dataset_config.hpp"

namespace gvio {

// "euroc" | "tumvi" | "4seasons" | "rosbag". Throws std::runtime_error saying what the path
// holds and which layouts are understood.
std::string detectDatasetFormat(const std::string& path);

// cfg.format "auto" detects. Relative calibration paths are tried as given, then against
// `config_dir` (the presets' folder). Throws std::runtime_error naming what is missing.
std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetConfig& cfg,
                                           const std::string& config_dir = "");

}  // namespace gvio
