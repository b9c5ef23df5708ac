#include "gvio/ros/ros_camera_info.hpp"

#include <ros/ros.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace gvio {

namespace {

std::shared_ptr<const CameraModel> cameraOf(const sensor_msgs::CameraInfo& m, const char* which) {
  const std::string where = std::string(which) + " CameraInfo";
  if (m.width == 0 || m.height == 0) throw std::invalid_argument(where + ": width/height are 0");
  const auto& K = m.K;
  if (!(K[0] > 0 && K[4] > 0))
    throw std::invalid_argument(where + ": K has no focal length (K[0], K[4] must be > 0)");
  const std::vector<double> intr = {K[0], K[4], K[2], K[5]};
  std::string model = m.distortion_model;
  std::vector<double> D(m.D.begin(), m.D.end());
  bool all_zero = true;
  for (double d : D) all_zero = all_zero && d == 0.0;
  if (D.empty() || all_zero) return makeCamera("pinhole", "none", m.width, m.height, intr, {});
  if (model == "plumb_bob" || model == "radtan") {
    if (D.size() < 4)
      throw std::invalid_argument(where + ": D of plumb_bob needs k1 k2 p1 p2 (got " +
                                  std::to_string(D.size()) + ")");
    if (D.size() > 4 && D[4] != 0.0)
      throw std::invalid_argument(where +
                                  ": D[4] (k3) is not supported; gvio's radtan has k1 k2 p1 p2");
    return makeCamera("pinhole", "radtan", m.width, m.height, intr, {D[0], D[1], D[2], D[3]});
  }
  if (model == "equidistant" || model == "fisheye") {
    if (D.size() < 4) throw std::invalid_argument(where + ": D of equidistant needs k1..k4");
    return makeCamera("pinhole", "equidistant", m.width, m.height, intr, {D[0], D[1], D[2], D[3]});
  }
  throw std::invalid_argument(where + ": distortion_model '" + model +
                              "' is not supported (plumb_bob, radtan, equidistant)");
}

Mat3 mat3Of(const boost::array<double, 9>& a) {
  Mat3 R;
  R << a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8];
  return R;
}

}  // namespace

RigCalibration rigFromCameraInfo(const sensor_msgs::CameraInfo& left,
                                 const sensor_msgs::CameraInfo& right, const SE3& T_b_c0,
                                 const ImuCalibration& imu) {
  auto cam0 = cameraOf(left, "left");
  auto cam1 = cameraOf(right, "right");
  const Mat3 R0 = mat3Of(left.R), R1 = mat3Of(right.R);
  for (const auto& [R, which] : {std::pair{R0, "left"}, std::pair{R1, "right"}})
    if ((R.transpose() * R - Mat3::Identity()).norm() > 1e-3 || R.determinant() < 0.0)
      throw std::invalid_argument(std::string(which) + " CameraInfo: R is not a rotation");
  const double fx1 = right.P[0], tx = right.P[3];
  if (!(fx1 > 0) || tx == 0.0)
    throw std::invalid_argument(
        "right CameraInfo: P carries no baseline (P[3] = -fx' * baseline must be non-zero; "
        "publish the stereo calibration's projection matrices)");
  const Vec3 t(tx / fx1, 0.0, 0.0);
  // p_c1 = R1^T (R0 p_c0 + t)
  const SE3 T_c1_c0(Mat3(R1.transpose() * R0), Vec3(R1.transpose() * t));
  RigCalibration rig;
  rig.stereo = StereoCalibration(cam0, cam1, T_b_c0, T_b_c0 * T_c1_c0.inverse());
  rig.imu = imu;
  return rig;
}

std::optional<RigCalibration> rigFromCameraInfoTopics(const RosConfig& rc,
                                                      const ImuCalibration& imu,
                                                      const std::atomic<bool>* stop) {
  if (rc.T_b_c0.size() != 16)
    throw std::invalid_argument("ros.T_b_c0 must have 16 values (row-major 4x4), got " +
                                std::to_string(rc.T_b_c0.size()));
  Mat4 T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = rc.T_b_c0[i];
  const SE3 T_b_c0(T);
  std::mutex m;
  std::optional<sensor_msgs::CameraInfo> info[2];
  ros::NodeHandle nh;
  std::vector<ros::Subscriber> subs;
  for (int cam = 0; cam < 2; ++cam)
    subs.push_back(nh.subscribe<sensor_msgs::CameraInfo>(
        cam == 0 ? rc.cam0_info_topic : rc.cam1_info_topic, 1,
        boost::function<void(const sensor_msgs::CameraInfoConstPtr&)>(
            [&, cam](const sensor_msgs::CameraInfoConstPtr& msg) {
              std::lock_guard<std::mutex> lock(m);
              info[cam] = *msg;
            })));
  spdlog::info("gvio ros: no camchain given, waiting for {} and {}", rc.cam0_info_topic,
               rc.cam1_info_topic);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(long(rc.camera_info_timeout_s * 1e3));
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(m);
      if (info[0] && info[1]) break;
      if (std::chrono::steady_clock::now() > deadline) {
        std::string missing;
        for (int cam = 0; cam < 2; ++cam)
          if (!info[cam])
            missing += (missing.empty() ? "" : ", ") +
                       (cam == 0 ? rc.cam0_info_topic : rc.cam1_info_topic);
        throw std::runtime_error(
            "no sensor_msgs/CameraInfo on " + missing + " within " +
            std::to_string(rc.camera_info_timeout_s) +
            " s: pass --calibration CAMCHAIN.yaml, or publish the camera info");
      }
    }
    if (stop && stop->load()) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& s : subs) s.shutdown();
  std::lock_guard<std::mutex> lock(m);
  return rigFromCameraInfo(*info[0], *info[1], T_b_c0, imu);
}

}  // namespace gvio
