#pragma once
// ROS 1 bags (format 2.0, uncompressed/bz2/lz4 chunks), read and written with Debian's ROS 1
// libraries (librosbag-storage-dev, libsensor-msgs-dev, libnav-msgs-dev); no ROS header
// leaks out of this interface. Without those libraries gvio still builds: rosbagSupported()
// is false and every function here throws a std::runtime_error saying so.
//
// Reading: stereo sensor_msgs/Image (or CompressedImage) on two topics, sensor_msgs/Imu,
// optional ground truth (nav_msgs/Odometry, geometry_msgs/PoseStamped or TransformStamped).
// Times are the messages' header stamps, never the bag's record times. Images are decoded
// while streaming (a VIODE bag is several GB); IMU and ground truth are read up front.
// Rates are measured from the stamps, not assumed. See docs/datasets.md.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gvio/io/dataset.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio {

bool rosbagSupported();

struct BagTopicInfo {
  std::string topic;
  std::string type;  // "sensor_msgs/Imu"
  size_t messages = 0;
};
// The bag's topics with their types and message counts (from the index; no message read).
std::vector<BagTopicInfo> listBagTopics(const std::string& path);

// Single topics, for tools and tests. Sorted by header stamp; duplicates and NaN samples
// dropped (counted in *warnings when given). Throw like RosbagReader.
std::vector<ImuSample> readBagImu(const std::string& path, const std::string& topic,
                                  std::vector<std::string>* warnings = nullptr);
// nav_msgs/Odometry, geometry_msgs/PoseStamped or TransformStamped.
std::vector<StampedPose> readBagPoses(const std::string& path, const std::string& topic);
struct BagImage {
  TimeNs t = 0;
  std::string encoding;
  cv::Mat gray;  // CV_8UC1
};
// Up to max_images (0 = all) images of a sensor_msgs/Image or CompressedImage topic.
std::vector<BagImage> readBagImages(const std::string& path, const std::string& topic,
                                    size_t max_images = 0);

struct RosbagReaderOptions {
  std::string cam0_topic = "/cam0/image_raw";
  std::string cam1_topic = "/cam1/image_raw";
  std::string imu_topic = "/imu0";
  std::string gt_topic = "/odometry";  // "" = none; a missing topic is a warning
  double stereo_tolerance_s = 1e-3;
  size_t max_frames = 0;  // 0 = all
};

class RosbagReader final : public DatasetReader {
 public:
  // Throws std::runtime_error naming the bag and the problem (not a bag, truncated, a topic
  // that is missing or of the wrong type, listing the topics the bag has).
  RosbagReader(const std::string& bag_path, const RigCalibration& calib,
               const RosbagReaderOptions& options = {});
  ~RosbagReader() override;

  bool next(DatasetEvent* event) override;
  const RigCalibration& calibration() const override;
  size_t numFrames() const override;
  // Ground truth from gt_topic, written as a TUM file in the temp folder (removed with the
  // reader); none if the bag has no such topic.
  std::optional<std::string> groundTruthPath() const override;
  std::vector<std::string> warnings() const override;
  std::string name() const override;

  const std::vector<StampedPose>& groundTruth() const;
  size_t numImuSamples() const;
  double imuRateHz() const;     // median of the stamp differences
  double cameraRateHz() const;  // from cam0's stamps (record times when not yet decoded)

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

struct RosbagWriteOptions {
  std::string compression = "none";  // none | bz2 | lz4
  std::string cam0_topic = "/cam0/image_raw";
  std::string cam1_topic = "/cam1/image_raw";
  std::string imu_topic = "/imu0";
  std::string gt_topic = "/odometry";
  std::string image_encoding = "bgr8";  // bgr8 (VIODE's 3 channels) | rgb8 | mono8 | mono16
  // Tests only: written into the encoding field instead of image_encoding ("" = no).
  std::string encoding_label;
  // Record time = header stamp + this, as in real recordings (the reader must not use it).
  double record_delay_s = 0.004;
};

// Writes every event of `source` (IMU as sensor_msgs/Imu, frames as two sensor_msgs/Image)
// and `truth` (nav_msgs/Odometry, pose and world-frame linear velocity) into a VIODE-style
// bag. Returns the number of stereo frames written.
size_t writeRosbag(const std::string& path, DatasetReader& source,
                   const std::vector<GroundTruthState>& truth, const RosbagWriteOptions& options = {});

// An ASL (EuRoC/TUM-VI/gvio sim) folder as a VIODE-style bag at `bag_path`, with its
// calibration beside it as `camchain.yaml` and `imu.yaml` (Kalibr), which openDataset finds.
// Ground truth is state_groundtruth_estimate0 (or mocap0) on gt_topic. Returns the frames.
size_t convertToRosbag(const std::string& asl_dir, const std::string& bag_path,
                       const RosbagWriteOptions& options = {});

}  // namespace gvio
