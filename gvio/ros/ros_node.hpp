#pragma once
// `gvio ros`: the pipeline of `gvio run` fed live from ROS 1 topics (Debian's roscpp), its
// estimates published back (docs/ros.md). This header is ROS-free; ros_node.cpp is built
// when roscpp is found, ros_node_missing.cpp (rosNodeSupported() false, the rest throwing
// with what to install) otherwise.
//
// Subscribes (names under dataset.*, as for bags): dataset.cam0_topic, dataset.cam1_topic
// (sensor_msgs/Image), dataset.imu_topic (sensor_msgs/Imu), and without a camchain the two
// cameras' sensor_msgs/CameraInfo (ros.cam0_info_topic, ros.cam1_info_topic).
// Publishes under ros.namespace (default /gvio):
//   odometry      nav_msgs/Odometry, frame rate: the body (IMU) pose in ros.world_frame with its
//                 6x6 covariance (ros.covariance), the body-frame velocity in the twist
//   imu_odometry  nav_msgs/Odometry, IMU rate: the last frame state propagated by the IMU
//   path          nav_msgs/Path (every ros.path_every frames)
//   landmarks     sensor_msgs/PointCloud2 (x y z float32) of the window (every ros.landmarks_every)
//   status        diagnostic_msgs/DiagnosticArray: state, counts, drops, timing, latency
//   tf            ros.world_frame -> ros.body_frame (ros.publish_tf)
#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/core/config.hpp"
#include "gvio/pipeline/runner.hpp"
#include "gvio/pipeline/system_config.hpp"

namespace gvio {

struct RosConfig {
  std::string ns = "/gvio";  // published topics' namespace
  std::string world_frame = "world";
  std::string body_frame = "imu";
  bool publish_tf = true;
  // Each odometry message carries the pose covariance (the one pipeline.pose_covariance
  // computes for trajectory_cov.txt; computed for the message even when that is off).
  bool covariance = true;
  int path_every = 10;      // frames between nav_msgs/Path messages (0: never)
  int landmarks_every = 5;  // frames between landmark clouds (0: never)
  int image_queue = 30;     // subscriber queues (messages)
  int imu_queue = 2000;
  int max_pending_frames = 2;  // frames waiting for the front-end; more drop the oldest
  double imu_wait_s = 0.1;     // a frame waits this long (wall) for the IMU to reach it
  double jump_back_s = 1.0;    // stamps jumping back more than this restart the estimator
  // Without a camchain (--calibration / dataset.calibration): the cameras from these
  // sensor_msgs/CameraInfo topics, the left camera's pose in the body (IMU) frame from
  // T_b_c0 (row-major 4x4), waiting at most camera_info_timeout_s.
  std::string cam0_info_topic = "/cam0/camera_info";
  std::string cam1_info_topic = "/cam1/camera_info";
  std::vector<double> T_b_c0 = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  double camera_info_timeout_s = 10.0;
};

void bindRosConfig(ConfigSchema& schema, RosConfig* cfg, const std::string& prefix);

bool rosNodeSupported();

// ros::init with the command line's ROS arguments (name:=value remappings, __name:=,
// __ns:=, __master:=, _param:=value), without ROS's own SIGINT handler (the caller's stop
// flag ends the node, then the outputs are written). Waits for the master (saying so every
// 5 s); false when *stop was set first.
bool rosInit(const std::vector<std::string>& ros_args, const std::string& node_name,
             const std::atomic<bool>* stop);

// The node's private parameters: ~config, ~calibration, ~out, ~set (a list of key=value)
// and any configuration key as ~key with its dots as slashes (~pipeline/threaded,
// ~ros/world_frame), turned into overrides in that order.
struct RosParams {
  std::string config, calibration, out;
  std::vector<std::string> overrides;
};
RosParams rosPrivateParams(const std::vector<std::string>& keys);

struct RosSession {
  RunResult result;
  nlohmann::json report;  // report.json's "ros": topics, counts, drops, latency
};

// Runs the node until *stop (or ROS shuts down): subscribes, feeds the live source,
// publishes. `rig` nullopt: the cameras from CameraInfo (RosConfig) and the IMU noise from
// `imu`. `prepare` installs the learned matcher on the runner (the application's hooks).
RosSession runRosSession(const SystemConfig& cfg, const RosConfig& rc,
                         std::optional<RigCalibration> rig, const ImuCalibration& imu,
                         const std::function<void(Runner&)>& prepare,
                         const std::atomic<bool>* stop);

}  // namespace gvio
