#pragma once
// ROS message decoding shared by the bag reader (rosbag_read.cpp) and writer
// (rosbag_write.cpp); defined in rosbag_decode.cpp. Internal to gvio/io: it includes the ROS
// headers, which only gvio_io's own sources see.
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gvio/core/measurements.hpp"
#include "gvio/io/ros_messages.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio::rosbag_detail {

constexpr const char* kImage = "sensor_msgs/Image";
constexpr const char* kCompressed = "sensor_msgs/CompressedImage";
constexpr const char* kImu = "sensor_msgs/Imu";
constexpr const char* kOdom = "nav_msgs/Odometry";
constexpr const char* kPose = "geometry_msgs/PoseStamped";
constexpr const char* kTransform = "geometry_msgs/TransformStamped";

inline TimeNs toNs(const ros::Time& t) { return static_cast<TimeNs>(t.toNSec()); }

inline ros::Time fromNs(TimeNs t) {
  ros::Time r;
  r.fromNSec(static_cast<uint64_t>(t));
  return r;
}

Quat quatOf(double w, double x, double y, double z);
using ros_msgs::decodeImage;
// Checks a serialized sensor_msgs/Image or CompressedImage record before it is deserialized:
// ROS's deserializer sizes the data vector from the record's own length field, so a corrupt
// field claiming 0x7fffffff bytes would allocate 2 GB before failing. Returns "" when every
// string and array length fits inside the record (and, for Image, data covers step * height).
std::string imageRecordProblem(const rosbag::MessageInstance& m, bool compressed);
cv::Mat decodeCompressed(const sensor_msgs::CompressedImage& m, std::string* why);
// Median rate (Hz) of a set of stamps; 0 with fewer than two distinct ones.
double medianRate(std::vector<TimeNs> t);

using WarnFn = std::function<void(const std::string&, const std::string&)>;
// Every sensor_msgs/Imu of `topic`, in bag order; bad samples are skipped through warn().
std::vector<ImuSample> imuOfTopic(rosbag::Bag& bag, const std::string& topic, const WarnFn& warn);
// The poses of a nav_msgs/Odometry, PoseStamped or TransformStamped topic (`type`).
std::vector<StampedPose> posesOfTopic(rosbag::Bag& bag, const std::string& topic,
                                      const std::string& type, const WarnFn& warn);

}  // namespace gvio::rosbag_detail
