#pragma once
// sensor_msgs decoding shared by the bag reader and the live node (gvio/ros), defined in
// ros_messages.cpp (built with the ROS 1 bag support). It includes ROS message headers: only
// gvio's ROS sources include it.
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include <opencv2/core.hpp>
#include <string>

#include "gvio/core/measurements.hpp"

namespace gvio::ros_msgs {

// The image as 8-bit gray (always a copy, never a view of the message), or an empty Mat with
// *why set; *unsupported is set when the encoding is not one gvio reads (mono8, mono16, bgr8,
// rgb8, bgra8, rgba8, bgr16, rgb16, 8UC1/3/4, 16UC1), as opposed to a malformed message.
cv::Mat decodeImage(const sensor_msgs::Image& m, std::string* why, bool* unsupported);
// The sample (t from the header stamp) and "" when usable, else why not ("with NaN/inf
// values", "with implausible values (...)"); *s is filled either way.
std::string decodeImu(const sensor_msgs::Imu& m, ImuSample* s);

}  // namespace gvio::ros_msgs
