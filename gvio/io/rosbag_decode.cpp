// ROS message decoding: images (raw and compressed), IMU and pose topics.
#include "gvio/io/rosbag_decode.hpp"

#include <console_bridge/console.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/image_io.hpp"
#include "gvio/io/rosbag_io.hpp"

namespace gvio::rosbag_detail {

Quat quatOf(double w, double x, double y, double z) {
  Quat q(w, x, y, z);
  return q.norm() > 1e-9 ? q.normalized() : Quat::Identity();
}

// Checks a serialized sensor_msgs/Image or CompressedImage record before it is deserialized:
// ROS's deserializer sizes the data vector from the record's own length field, so a corrupt
// field claiming 0x7fffffff bytes would allocate 2 GB before failing. Returns "" when every
// string and array length fits inside the record (and, for Image, data covers step * height).
std::string imageRecordProblem(const rosbag::MessageInstance& m, bool compressed) {
  std::vector<uint8_t> raw(m.size());
  try {
    ros::serialization::OStream out(raw.data(), static_cast<uint32_t>(raw.size()));
    m.write(out);
  } catch (const std::exception& e) {
    return std::string("unreadable record (") + e.what() + ")";
  }
  size_t pos = 0;
  bool ok = true;
  const auto u32 = [&]() -> uint64_t {
    if (pos + 4 > raw.size()) return ok = false, 0;
    uint32_t v;
    std::memcpy(&v, raw.data() + pos, 4);
    pos += 4;
    return v;
  };
  const auto skip = [&](uint64_t n) {
    if (n > raw.size() - std::min(pos, raw.size())) return ok = false, void();
    pos += n;
  };
  u32(), u32(), u32();  // header: seq, stamp
  skip(u32());          // frame_id
  uint64_t height = 0, step = 0;
  if (!compressed) {
    height = u32();
    u32();        // width
    skip(u32());  // encoding
    skip(1);      // is_bigendian
    step = u32();
  } else {
    skip(u32());  // format
  }
  const uint64_t data = u32();
  if (!ok) return "record of " + std::to_string(raw.size()) + " bytes ends inside its header";
  if (data > raw.size() - pos)
    return "data claims " + std::to_string(data) + " bytes but the record holds " +
           std::to_string(raw.size() - pos);
  if (!compressed && data < step * height)
    return "data holds " + std::to_string(data) +
           " bytes, less than step x height = " + std::to_string(step) + " x " +
           std::to_string(height);
  return "";
}

cv::Mat decodeCompressed(const sensor_msgs::CompressedImage& m, std::string* why) {
  const cv::Mat buf(1, static_cast<int>(m.data.size()), CV_8UC1,
                    const_cast<uint8_t*>(m.data.data()));
  if (!imageFormatSupported(m.data.data(), m.data.size())) {
    *why = "compressed image (format '" + m.format + "') is not " + supportedImageFormats();
    return cv::Mat();
  }
  cv::Mat raw;
  try {
    raw = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
  }
  if (raw.empty()) {
    *why = "compressed image (format '" + m.format + "') cannot be decoded";
    return cv::Mat();
  }
  return toGray8(raw);
}

double medianRate(std::vector<TimeNs> t) {
  if (t.size() < 2) return 0.0;
  std::sort(t.begin(), t.end());
  std::vector<TimeNs> d;
  for (size_t i = 1; i < t.size(); ++i)
    if (t[i] > t[i - 1]) d.push_back(t[i] - t[i - 1]);
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return 1e9 / static_cast<double>(d[d.size() / 2]);
}

std::vector<ImuSample> imuOfTopic(rosbag::Bag& bag, const std::string& topic, const WarnFn& warn) {
  std::vector<ImuSample> imu;
  rosbag::View v(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : v) {
    auto msg = m.instantiate<sensor_msgs::Imu>();
    if (!msg) continue;
    ImuSample s;
    const std::string bad = ros_msgs::decodeImu(*msg, &s);
    if (s.t == 0) {
      warn(topic + ": messages with a zero header stamp (record time used)", "");
      s.t = toNs(m.getTime());
    }
    if (!bad.empty()) {
      warn(topic + ": samples " + bad + ", skipped", std::to_string(s.t));
      continue;
    }
    imu.push_back(s);
  }
  std::stable_sort(imu.begin(), imu.end(),
                   [](const ImuSample& a, const ImuSample& b) { return a.t < b.t; });
  std::vector<ImuSample> unique;
  for (const ImuSample& s : imu) {
    if (!unique.empty() && s.t == unique.back().t) {
      warn(topic + ": samples with a duplicate header stamp, skipped", std::to_string(s.t));
      continue;
    }
    unique.push_back(s);
  }
  return unique;
}

std::vector<StampedPose> posesOfTopic(rosbag::Bag& bag, const std::string& topic,
                                      const std::string& type, const WarnFn& warn) {
  std::vector<StampedPose> gt;
  rosbag::View v(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : v) {
    StampedPose p;
    if (type == kOdom) {
      auto o = m.instantiate<nav_msgs::Odometry>();
      if (!o) continue;
      const auto& q = o->pose.pose.orientation;
      const auto& x = o->pose.pose.position;
      p.t = toNs(o->header.stamp);
      p.T_w_b = SE3(quatOf(q.w, q.x, q.y, q.z), Vec3(x.x, x.y, x.z));
    } else if (type == kPose) {
      auto o = m.instantiate<geometry_msgs::PoseStamped>();
      if (!o) continue;
      const auto& q = o->pose.orientation;
      const auto& x = o->pose.position;
      p.t = toNs(o->header.stamp);
      p.T_w_b = SE3(quatOf(q.w, q.x, q.y, q.z), Vec3(x.x, x.y, x.z));
    } else if (type == kTransform) {
      auto o = m.instantiate<geometry_msgs::TransformStamped>();
      if (!o) continue;
      const auto& q = o->transform.rotation;
      const auto& x = o->transform.translation;
      p.t = toNs(o->header.stamp);
      p.T_w_b = SE3(quatOf(q.w, q.x, q.y, q.z), Vec3(x.x, x.y, x.z));
    } else {
      throw std::runtime_error("topic '" + topic + "' is " + type +
                               ", not nav_msgs/Odometry, PoseStamped or TransformStamped");
    }
    if (!p.T_w_b.translation().allFinite()) {
      warn(topic + ": poses with NaN/inf values, skipped", std::to_string(p.t));
      continue;
    }
    if (p.t == 0) p.t = toNs(m.getTime());
    gt.push_back(p);
  }
  std::stable_sort(gt.begin(), gt.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  gt.erase(std::unique(gt.begin(), gt.end(),
                       [](const StampedPose& a, const StampedPose& b) { return a.t == b.t; }),
           gt.end());
  return gt;
}

}  // namespace gvio::rosbag_detail
