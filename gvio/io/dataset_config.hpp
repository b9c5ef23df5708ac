#pragma once
// How `gvio run` opens a dataset: its layout, where its calibration comes from when the
// dataset does not carry one (TUM-VI, 4Seasons, ROS bags), the topics of a ROS bag, and IMU
// noise values for datasets that publish none. Bound under "dataset." in SystemConfig.
#include <string>

#include "gvio/core/calibration.hpp"
#include "gvio/core/config.hpp"

namespace gvio {

struct DatasetConfig {
  // auto | euroc | tumvi | 4seasons | rosbag. auto: a .bag file is a ROS bag; a folder with
  // times.txt and undistorted_images/ is 4Seasons; mav0/ with mocap0/ and no
  // state_groundtruth_estimate0/ is TUM-VI; other mav0/ folders are EuRoC.
  std::string format = "auto";
  // Kalibr camchain (T_cam_imu per camera). Relative paths are tried against the working
  // directory, then the config folder. "" = the dataset's own (EuRoC sensor.yaml, a
  // camchain.yaml beside a bag, 4Seasons' calibration/ folder).
  std::string calibration;
  // Kalibr IMU YAML (imu0: noise densities, update_rate); "" = the dataset's own or the
  // imu_* values below.
  std::string imu_calibration;
  // ROS bag topics (VIODE's by default). gt_topic may be "" (no ground truth); it may carry
  // nav_msgs/Odometry, geometry_msgs/PoseStamped or geometry_msgs/TransformStamped.
  std::string cam0_topic = "/cam0/image_raw";
  std::string cam1_topic = "/cam1/image_raw";
  std::string imu_topic = "/imu0";
  std::string gt_topic = "/odometry";
  // Left/right images (or 4Seasons frames) whose stamps differ by at most this are a pair (s).
  double stereo_tolerance_s = 0.001;
  // 4Seasons: "undistorted" (rectified pinhole, as distributed) or "distorted" (raw fisheye,
  // KB4 from calibration/camchain.yaml).
  std::string fourseasons_images = "undistorted";
  // IMU noise (continuous-time densities). 0 = keep the dataset's calibration value; a
  // value > 0 replaces it (the presets of datasets without an IMU calibration set these).
  double imu_gyro_noise_density = 0.0;
  double imu_gyro_random_walk = 0.0;
  double imu_accel_noise_density = 0.0;
  double imu_accel_random_walk = 0.0;
};

void bindDatasetConfig(ConfigSchema& schema, DatasetConfig* cfg, const std::string& prefix);

// Replaces the calibration's noise values by the config's non-zero ones.
void applyImuNoise(const DatasetConfig& cfg, ImuCalibration* imu);

}  // namespace gvio
