#pragma once
// What every dataset reader yields: IMU samples and stereo frames in time order.
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/core/lie.hpp"
#include "gvio/core/measurements.hpp"
#include "gvio/core/time.hpp"

namespace gvio {

struct StereoFrame {
  TimeNs t = 0;
  int index = 0;  // 0-based position among the dataset's stereo frames
  cv::Mat left;   // CV_8UC1
  cv::Mat right;  // CV_8UC1
};

struct DatasetEvent {
  enum class Type { kImu, kFrame };
  Type type = Type::kImu;
  ImuSample imu;
  StereoFrame frame;
};

// Yields events in time order; every IMU sample with t <= a frame's t comes before that
// frame. Images are read from disk only when their frame is yielded.
class DatasetReader {
 public:
  virtual ~DatasetReader() = default;
  // False at the end. Throws std::runtime_error (naming the file) on unrecoverable input.
  virtual bool next(DatasetEvent* event) = 0;
  virtual const RigCalibration& calibration() const = 0;
  virtual size_t numFrames() const = 0;
  // Path of the dataset's own ground truth, if it has one.
  virtual std::optional<std::string> groundTruthPath() const = 0;
  // Counted, skipped problems ("cam1/data.csv: 4 rows without an image file").
  virtual std::vector<std::string> warnings() const = 0;
  virtual std::string name() const = 0;
  // A live source (gvio ros): next() blocks until data arrives and returns false once the
  // source is closed; numFrames() is unknown (0) and start_frame/max_frames do not apply.
  virtual bool live() const { return false; }
};

}  // namespace gvio
