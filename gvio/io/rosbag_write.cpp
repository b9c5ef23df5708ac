// Writing ROS 1 bags (the simulator's --format rosbag, conversions, tests).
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
#include "gvio/io/rosbag_decode.hpp"
#include "gvio/io/rosbag_io.hpp"

namespace gvio {

namespace fs = std::filesystem;
using namespace rosbag_detail;

namespace {

nav_msgs::Odometry odometryOf(const GroundTruthState& s) {
  nav_msgs::Odometry m;
  m.header.stamp = fromNs(s.t);
  m.header.frame_id = "world";
  m.child_frame_id = "body";
  const Vec3 p = s.T_w_b.translation();
  const Quat q(s.T_w_b.rotation());
  m.pose.pose.position.x = p.x(), m.pose.pose.position.y = p.y(), m.pose.pose.position.z = p.z();
  m.pose.pose.orientation.w = q.w(), m.pose.pose.orientation.x = q.x();
  m.pose.pose.orientation.y = q.y(), m.pose.pose.orientation.z = q.z();
  m.twist.twist.linear.x = s.v_w.x(), m.twist.twist.linear.y = s.v_w.y();
  m.twist.twist.linear.z = s.v_w.z();
  return m;
}

sensor_msgs::Imu imuMessageOf(const ImuSample& s, uint32_t seq) {
  sensor_msgs::Imu m;
  m.header.stamp = fromNs(s.t);
  m.header.seq = seq;
  m.header.frame_id = "imu";
  m.orientation_covariance[0] = -1;  // no orientation estimate (REP 145)
  m.angular_velocity.x = s.gyro.x(), m.angular_velocity.y = s.gyro.y();
  m.angular_velocity.z = s.gyro.z();
  m.linear_acceleration.x = s.accel.x(), m.linear_acceleration.y = s.accel.y();
  m.linear_acceleration.z = s.accel.z();
  return m;
}

}  // namespace

size_t writeRosbag(const std::string& path, DatasetReader& source,
                   const std::vector<GroundTruthState>& truth, const RosbagWriteOptions& o) {
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot write bag (" + e.what() + ")");
  }
  if (o.compression == "bz2")
    bag.setCompression(rosbag::compression::BZ2);
  else if (o.compression == "lz4")
    bag.setCompression(rosbag::compression::LZ4);
  else if (o.compression != "none")
    throw std::runtime_error("bag compression must be none, bz2 or lz4");
  if (o.image_encoding != "bgr8" && o.image_encoding != "rgb8" && o.image_encoding != "mono8" &&
      o.image_encoding != "mono16")
    throw std::runtime_error("bag image encoding must be bgr8, rgb8, mono8 or mono16");
  const TimeNs delay = secToNs(o.record_delay_s);
  // Ground truth interleaved in time order with the sensor messages.
  size_t next_gt = 0;
  const auto writeGtUpTo = [&](TimeNs t) {
    for (; next_gt < truth.size() && truth[next_gt].t <= t; ++next_gt) {
      const GroundTruthState& s = truth[next_gt];
      bag.write(o.gt_topic, fromNs(s.t + delay), odometryOf(s));
    }
  };
  size_t frames = 0;
  uint32_t seq_imu = 0, seq_img = 0;
  DatasetEvent ev;
  while (source.next(&ev)) {
    if (ev.type == DatasetEvent::Type::kImu) {
      writeGtUpTo(ev.imu.t);
      bag.write(o.imu_topic, fromNs(ev.imu.t + delay), imuMessageOf(ev.imu, seq_imu++));
      continue;
    }
    writeGtUpTo(ev.frame.t);
    const cv::Mat* imgs[2] = {&ev.frame.left, &ev.frame.right};
    const std::string* topics[2] = {&o.cam0_topic, &o.cam1_topic};
    for (int c = 0; c < 2; ++c) {
      cv::Mat img = *imgs[c];
      if (o.image_encoding == "bgr8" || o.image_encoding == "rgb8")
        cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
      if (o.image_encoding == "mono16") img.convertTo(img, CV_16U, 257.0);  // 255 -> 65535
      if (!img.isContinuous()) img = img.clone();
      sensor_msgs::Image m;
      m.header.stamp = fromNs(ev.frame.t);
      m.header.seq = seq_img;
      m.header.frame_id = c == 0 ? "cam0" : "cam1";
      m.height = static_cast<uint32_t>(img.rows);
      m.width = static_cast<uint32_t>(img.cols);
      m.encoding = o.encoding_label.empty() ? o.image_encoding : o.encoding_label;
      m.is_bigendian = 0;
      m.step = static_cast<uint32_t>(img.cols * img.elemSize());
      m.data.assign(img.data, img.data + img.total() * img.elemSize());
      // The right image is recorded a little later, as two camera drivers would.
      bag.write(*topics[c], fromNs(ev.frame.t + delay + c * 1000000), m);
    }
    ++seq_img;
    ++frames;
  }
  writeGtUpTo(std::numeric_limits<TimeNs>::max());
  bag.close();
  return frames;
}

size_t convertToRosbag(const std::string& asl_dir, const std::string& bag_path,
                       const RosbagWriteOptions& options) {
  EurocReader reader(asl_dir);
  std::vector<GroundTruthState> truth;
  if (reader.groundTruthPath()) truth = readEurocGroundTruth(*reader.groundTruthPath());
  const fs::path dir = fs::path(bag_path).parent_path();
  if (!dir.empty()) fs::create_directories(dir);
  writeKalibrCamchain((dir / "camchain.yaml").string(), reader.calibration().stereo);
  writeKalibrImu((dir / "imu.yaml").string(), reader.calibration().imu);
  return writeRosbag(bag_path, reader, truth, options);
}

}  // namespace gvio
