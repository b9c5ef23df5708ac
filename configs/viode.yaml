# gvio preset for VIODE (ROS 1 bags: city_day/, city_night/, parking_lot/ x {0_none, 1_low,
# 2_mid, 3_high}.bag). Only the keys that differ from the defaults are listed; every other
# key keeps the default shown in configs/euroc.yaml. Change any with --set key=value.
dataset:
  format: rosbag
  calibration: calib/viode_camchain.yaml  # VIODE's public calibration (relative: this folder)
  cam0_topic: /cam0/image_raw  # sensor_msgs/Image; the encoding (bgr8/rgb8/mono8) is read per message
  cam1_topic: /cam1/image_raw
  imu_topic: /imu0  # sensor_msgs/Imu; the rate is measured from the header stamps
  gt_topic: /odometry  # nav_msgs/Odometry ground truth
  # IMU noise: the values VIODE's own VINS-Fusion config calls "the original parameters used
  # in VIODE paper" (acc_n 0.2, gyr_n 0.05, acc_w 0.02, gyr_w 4.0e-5; commit be88d87).
  imu_accel_noise_density: 0.2
  imu_gyro_noise_density: 0.05
  imu_accel_random_walk: 0.02
  imu_gyro_random_walk: 4.0e-5
