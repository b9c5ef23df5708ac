#pragma once
// A stereo rig from two sensor_msgs/CameraInfo messages (gvio ros without a camchain):
// intrinsics from K, distortion from D ("plumb_bob"/"radtan" k1 k2 p1 p2 [k3 = 0 only],
// "equidistant" k1..k4, or none), the left-right extrinsics from the rectification (R) and
// projection (P) matrices of the stereo calibration: with rectified points
// p_r0 = R0 p_c0, p_r1 = R1 p_c1 and P1's Tx = -fx' b, p_r1 = p_r0 + (Tx / fx', 0, 0).
// The camera-IMU extrinsics come from the config (ros.T_b_c0). Internal to gvio/ros.
#include <sensor_msgs/CameraInfo.h>

#include <atomic>
#include <optional>

#include "gvio/core/calibration.hpp"
#include "gvio/ros/ros_node.hpp"

namespace gvio {

// Throws std::invalid_argument naming the message field at fault (unsupported model,
// malformed K/R/P, no baseline).
RigCalibration rigFromCameraInfo(const sensor_msgs::CameraInfo& left,
                                 const sensor_msgs::CameraInfo& right, const SE3& T_b_c0,
                                 const ImuCalibration& imu);

// Waits (spinning threads already running) for one message on each of rc's CameraInfo
// topics, at most rc.camera_info_timeout_s; nullopt when *stop was set first. Throws on a
// timeout, naming the topics that sent nothing.
std::optional<RigCalibration> rigFromCameraInfoTopics(const RosConfig& rc,
                                                      const ImuCalibration& imu,
                                                      const std::atomic<bool>* stop);

}  // namespace gvio
