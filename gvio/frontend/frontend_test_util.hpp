#pragma once
// Shared helpers of the frontend tests: the real EuRoC fixtures, read in place.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/io/dataset.hpp"

namespace gvio::test {

inline std::string sharedDir() { return GVIO_SHARED_DIR; }

inline std::string inflightDir() {
  return sharedDir() + "/fixtures/euroc/V1_01_inflight10/frontend";
}

inline std::string static95Mav0() { return sharedDir() + "/fixtures/euroc/V1_01_static95/mav0"; }

// The V1_01 rig from the fixture's own sensor.yaml files (inflight10 uses the same rig).
inline const StereoCalibration& eurocStereo() {
  static const StereoCalibration calib = readEurocCalibration(static95Mav0()).stereo;
  return calib;
}

// The 10 in-flight stereo pairs in time order (file names are the ns stamps).
inline std::vector<StereoFrame> inflightFrames() {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(inflightDir() + "/cam0"))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::vector<StereoFrame> frames;
  for (const std::string& n : names) {
    StereoFrame f;
    f.t = std::stoll(n.substr(0, n.find('.')));
    f.index = static_cast<int>(frames.size());
    f.left = cv::imread(inflightDir() + "/cam0/" + n, cv::IMREAD_GRAYSCALE);
    f.right = cv::imread(inflightDir() + "/cam1/" + n, cv::IMREAD_GRAYSCALE);
    if (f.left.empty() || f.right.empty()) throw std::runtime_error("cannot read fixture " + n);
    frames.push_back(f);
  }
  return frames;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace gvio::test
