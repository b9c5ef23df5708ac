// The rig from two sensor_msgs/CameraInfo messages (gvio ros without a camchain): the
// left-right extrinsics recovered from OpenCV's stereo rectification of a known rig.
#ifdef GVIO_HAVE_ROSCPP
#include "gvio/ros/ros_camera_info.hpp"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace gvio {
namespace {

sensor_msgs::CameraInfo infoOf(const cv::Mat& K, const cv::Mat& D, const cv::Mat& R,
                               const cv::Mat& P) {
  sensor_msgs::CameraInfo m;
  m.width = 752;
  m.height = 480;
  m.distortion_model = "plumb_bob";
  for (int i = 0; i < D.cols; ++i) m.D.push_back(D.at<double>(i));
  for (int i = 0; i < 9; ++i) m.K[i] = K.at<double>(i / 3, i % 3);
  for (int i = 0; i < 9; ++i) m.R[i] = R.at<double>(i / 3, i % 3);
  for (int i = 0; i < 12; ++i) m.P[i] = P.at<double>(i / 4, i % 4);
  return m;
}

struct Rectified {
  sensor_msgs::CameraInfo left, right;
  SE3 T_c1_c0;
};

Rectified rectifiedRig() {
  const Mat3 R = Eigen::AngleAxisd(0.02, Vec3(0.3, 1.0, -0.2).normalized()).toRotationMatrix();
  const Vec3 t(-0.11, 0.002, 0.0015);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 458.6, 0, 367.2, 0, 457.3, 248.4, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.28, 0.07, 1.9e-4, 1.8e-5, 0.0);
  cv::Mat Rcv, Tcv, R0, R1, P0, P1, Q;
  cv::eigen2cv(R, Rcv);
  cv::eigen2cv(t, Tcv);
  cv::stereoRectify(K, D, K, D, cv::Size(752, 480), Rcv, Tcv, R0, R1, P0, P1, Q);
  return {infoOf(K, D, R0, P0), infoOf(K, D, R1, P1), SE3(R, t)};
}

TEST(RosCameraInfo, TheStereoExtrinsicsComeBackFromTheRectification) {
  const Rectified r = rectifiedRig();
  const SE3 T_b_c0(Eigen::AngleAxisd(0.1, Vec3::UnitX()).toRotationMatrix(),
                   Vec3(0.05, -0.02, 0.01));
  ImuCalibration imu;
  imu.gyro_noise_density = 3e-3;
  const RigCalibration rig = rigFromCameraInfo(r.left, r.right, T_b_c0, imu);
  const SE3 got = rig.stereo.T_c1_c0();
  EXPECT_LT((got.translation() - r.T_c1_c0.translation()).norm(), 1e-9);
  EXPECT_LT(so3::log(Quat(Mat3(got.rotation().transpose() * r.T_c1_c0.rotation()))).norm(), 1e-9);
  EXPECT_LT((rig.stereo.T_b_c(0).translation() - T_b_c0.translation()).norm(), 1e-12);
  EXPECT_EQ(rig.imu.gyro_noise_density, 3e-3);
  // The camera is K with plumb_bob's k1 k2 p1 p2: a point projects as OpenCV projects it.
  const Vec3 p(0.4, -0.3, 2.0);
  std::vector<cv::Point3d> pts = {{p.x(), p.y(), p.z()}};
  std::vector<cv::Point2d> uv;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 458.6, 0, 367.2, 0, 457.3, 248.4, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 4) << -0.28, 0.07, 1.9e-4, 1.8e-5);
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, uv);
  Vec2 mine;
  ASSERT_TRUE(rig.stereo.camera(0).project(p, &mine));
  EXPECT_LT((mine - Vec2(uv[0].x, uv[0].y)).norm(), 1e-6);
}

TEST(RosCameraInfo, WhatCannotBeUsedIsNamed) {
  Rectified r = rectifiedRig();
  const auto fails = [&](const sensor_msgs::CameraInfo& l, const sensor_msgs::CameraInfo& rr,
                         const std::string& says) {
    try {
      rigFromCameraInfo(l, rr, SE3(), ImuCalibration{});
      ADD_FAILURE() << "no error; expected one saying " << says;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  sensor_msgs::CameraInfo no_baseline = r.right;
  no_baseline.P[3] = 0.0;
  fails(r.left, no_baseline, "P carries no baseline");
  sensor_msgs::CameraInfo k3 = r.left;
  k3.D[4] = 0.01;
  fails(k3, r.right, "k3");
  sensor_msgs::CameraInfo rational = r.left;
  rational.distortion_model = "rational_polynomial";
  fails(rational, r.right, "'rational_polynomial' is not supported");
  sensor_msgs::CameraInfo no_k = r.left;
  no_k.K[0] = 0.0;
  fails(no_k, r.right, "K has no focal length");
  sensor_msgs::CameraInfo bad_r = r.right;
  bad_r.R[0] = 3.0;
  fails(r.left, bad_r, "right CameraInfo: R is not a rotation");
}

}  // namespace
}  // namespace gvio
#endif  // GVIO_HAVE_ROSCPP
