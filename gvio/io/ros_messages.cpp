// sensor_msgs decoding shared by the bag reader (gvio/io/rosbag_*.cpp) and the live node
// (gvio/ros): images to 8-bit gray, IMU messages to samples.
#include "gvio/io/ros_messages.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "gvio/io/image_io.hpp"

namespace gvio::ros_msgs {

cv::Mat decodeImage(const sensor_msgs::Image& m, std::string* why, bool* unsupported) {
  std::string enc = m.encoding;
  std::transform(enc.begin(), enc.end(), enc.begin(), ::tolower);
  int type = -1, code = -1;
  if (enc == "mono8" || enc == "8uc1")
    type = CV_8UC1;
  else if (enc == "mono16" || enc == "16uc1")
    type = CV_16UC1;
  else if (enc == "bgr8" || enc == "8uc3")
    type = CV_8UC3;
  else if (enc == "rgb8")
    type = CV_8UC3, code = cv::COLOR_RGB2GRAY;
  else if (enc == "bgra8" || enc == "8uc4")
    type = CV_8UC4;
  else if (enc == "rgba8")
    type = CV_8UC4, code = cv::COLOR_RGBA2GRAY;
  else if (enc == "bgr16")
    type = CV_16UC3;
  else if (enc == "rgb16")
    type = CV_16UC3, code = cv::COLOR_RGB2GRAY;
  if (type < 0) {
    *unsupported = true;
    *why = "encoding '" + m.encoding +
           "' is not supported (mono8, mono16, bgr8, rgb8, bgra8, rgba8, bgr16, rgb16, 8UC1/3/4, "
           "16UC1)";
    return cv::Mat();
  }
  const size_t row_bytes = static_cast<size_t>(m.width) * CV_ELEM_SIZE(type);
  if (m.width == 0 || m.height == 0 || m.step < row_bytes ||
      m.data.size() < static_cast<size_t>(m.step) * m.height) {
    *why = "image data does not match its header (" + std::to_string(m.width) + "x" +
           std::to_string(m.height) + " " + m.encoding + ", step " + std::to_string(m.step) + ", " +
           std::to_string(m.data.size()) + " bytes)";
    return cv::Mat();
  }
  cv::Mat view(static_cast<int>(m.height), static_cast<int>(m.width), type,
               const_cast<uint8_t*>(m.data.data()), m.step);
  cv::Mat img = view;
  if (CV_MAT_DEPTH(type) == CV_16U && m.is_bigendian) {
    img = view.clone();
    for (int r = 0; r < img.rows; ++r) {
      uint16_t* p = img.ptr<uint16_t>(r);
      for (int c = 0; c < img.cols * img.channels(); ++c)
        p[c] = static_cast<uint16_t>((p[c] >> 8) | (p[c] << 8));
    }
  }
  if (code >= 0) {
    // RGB order: toGray8 assumes OpenCV's BGR, so swap first (16-bit data shifted by toGray8).
    cv::Mat bgr;
    cv::cvtColor(img, bgr, img.channels() == 4 ? cv::COLOR_RGBA2BGRA : cv::COLOR_RGB2BGR);
    img = bgr;
  }
  return toGray8(img);  // copies: never a view of the message buffer
}

std::string decodeImu(const sensor_msgs::Imu& m, ImuSample* s) {
  s->t = static_cast<TimeNs>(m.header.stamp.toNSec());
  s->gyro = Vec3(m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z);
  s->accel = Vec3(m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z);
  return imuSampleProblem(*s);
}

}  // namespace gvio::ros_msgs
