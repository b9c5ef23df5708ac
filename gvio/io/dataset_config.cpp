#include "gvio/io/dataset_config.hpp"

// The configuration keys as a table: one s.add(key, &field, doc, range) per parameter. The
// duplicates tool pairs these lines by shape with the other modules' tables; they are data.
namespace gvio {

void bindDatasetConfig(ConfigSchema& s, DatasetConfig* c, const std::string& prefix) {
  const std::string p = prefix.empty() ? "" : prefix + ".";
  s.addChoice(p + "format", &c->format, {"auto", "euroc", "tumvi", "4seasons", "rosbag"},
              "dataset layout (auto: detected from the path)");
  s.add(p + "calibration", &c->calibration,
        "Kalibr camchain for datasets without their own (\"\": the dataset's; relative to the config folder)");
  s.add(p + "imu_calibration", &c->imu_calibration,
        "Kalibr IMU yaml (\"\": the dataset's, or the imu_* values below)");
  s.add(p + "cam0_topic", &c->cam0_topic, "ROS bag: left image topic (sensor_msgs/Image)");
  s.add(p + "cam1_topic", &c->cam1_topic, "ROS bag: right image topic (sensor_msgs/Image)");
  s.add(p + "imu_topic", &c->imu_topic, "ROS bag: IMU topic (sensor_msgs/Imu)");
  s.add(p + "gt_topic", &c->gt_topic,
        "ROS bag: ground-truth topic (nav_msgs/Odometry, PoseStamped or TransformStamped; \"\": none)");
  s.add(p + "stereo_tolerance_s", &c->stereo_tolerance_s,
        "left and right stamps within this are one stereo pair (s)",
        Range::between(0, 10));
  s.addChoice(p + "fourseasons_images", &c->fourseasons_images, {"undistorted", "distorted"},
              "4Seasons: rectified pinhole images or the raw fisheye ones");
  s.add(p + "imu_gyro_noise_density", &c->imu_gyro_noise_density,
        "gyro noise density (rad/s/sqrt(Hz)); 0: the dataset's calibration",
        Range::atLeast(0));
  s.add(p + "imu_gyro_random_walk", &c->imu_gyro_random_walk,
        "gyro random walk (rad/s^2/sqrt(Hz)); 0: the dataset's calibration",
        Range::atLeast(0));
  s.add(p + "imu_accel_noise_density", &c->imu_accel_noise_density,
        "accel noise density (m/s^2/sqrt(Hz)); 0: the dataset's calibration",
        Range::atLeast(0));
  s.add(p + "imu_accel_random_walk", &c->imu_accel_random_walk,
        "accel random walk (m/s^3/sqrt(Hz)); 0: the dataset's calibration",
        Range::atLeast(0));
}

void applyImuNoise(const DatasetConfig& c, ImuCalibration* imu) {
  if (c.imu_gyro_noise_density > 0) imu->gyro_noise_density = c.imu_gyro_noise_density;
  if (c.imu_gyro_random_walk > 0) imu->gyro_random_walk = c.imu_gyro_random_walk;
  if (c.imu_accel_noise_density > 0) imu->accel_noise_density = c.imu_accel_noise_density;
  if (c.imu_accel_random_walk > 0) imu->accel_random_walk = c.imu_accel_random_walk;
}

}  // namespace gvio
