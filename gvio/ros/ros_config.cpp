#include "gvio/ros/ros_node.hpp"

// The ros.* keys as a table (see system_config.cpp).
namespace gvio {

void bindRosConfig(ConfigSchema& s, RosConfig* c, const std::string& p) {
  s.add(p + ".namespace", &c->ns, "namespace of the published topics");
  s.add(p + ".world_frame", &c->world_frame, "frame id of the poses (gravity along -z)");
  s.add(p + ".body_frame", &c->body_frame, "frame id of the body (IMU) frame");
  s.add(p + ".publish_tf", &c->publish_tf, "broadcast world_frame -> body_frame on tf");
  s.add(p + ".covariance", &c->covariance,
        "put the pose's 6x6 marginal covariance into each odometry message (that of "
        "pipeline.pose_covariance, computed for it even when that is off)");
  s.add(p + ".path_every", &c->path_every, "frames between nav_msgs/Path messages (0: never)",
        Range::atLeast(0));
  s.add(p + ".landmarks_every", &c->landmarks_every,
        "frames between landmark point clouds (0: never)", Range::atLeast(0));
  s.add(p + ".image_queue", &c->image_queue, "image subscribers' queue (messages)",
        Range::between(1, 10000));
  s.add(p + ".imu_queue", &c->imu_queue, "IMU subscriber's queue (messages)",
        Range::between(1, 100000));
  s.add(p + ".max_pending_frames", &c->max_pending_frames,
        "stereo frames waiting for the front-end; a newer one drops the oldest",
        Range::between(1, 1000));
  s.add(p + ".imu_wait_s", &c->imu_wait_s,
        "a frame waits at most this long (wall clock) for the IMU to reach its stamp (s)",
        Range::between(0, 10));
  s.add(p + ".jump_back_s", &c->jump_back_s,
        "stamps going back by more than this reset the input and restart the estimator (s); "
        "smaller steps back drop the message",
        Range::above(0));
  s.add(p + ".cam0_info_topic", &c->cam0_info_topic,
        "sensor_msgs/CameraInfo of the left camera (used without a camchain)");
  s.add(p + ".cam1_info_topic", &c->cam1_info_topic,
        "sensor_msgs/CameraInfo of the right camera (used without a camchain)");
  s.add(p + ".T_b_c0", &c->T_b_c0,
        "with CameraInfo: the left camera in the body (IMU) frame, row-major 4x4");
  s.add(p + ".camera_info_timeout_s", &c->camera_info_timeout_s,
        "with CameraInfo: how long to wait for both messages (s)", Range::above(0));
}

}  // namespace gvio
