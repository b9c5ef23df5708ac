# gvio preset for 4Seasons recordings (a recording folder with times.txt, imu.txt,
# GNSSPoses.txt, undistorted_images/; the calibration/ folder beside it). Only the keys that
# differ from the defaults are listed; every other key keeps the default shown in
# configs/euroc.yaml. Change any with --set key=value.
dataset:
  format: 4seasons
  fourseasons_images: undistorted  # rectified 800x400 pinhole; "distorted" = raw KB4 fisheye
  # IMU noise: 4Seasons publishes no noise model. These are the values of the dataset
  # authors' own Basalt and ORB-SLAM3 configs (NiclasZeller/4seasons_tools: accel 0.006,
  # gyro 0.0014; gyro walk 1e-4; accel walk 1e-3 from Basalt's accel_bias_std, the larger of
  # the two tools' values). DM-VIO's inflated 0.102/0.041 were tuned for its own weighting.
  imu_accel_noise_density: 0.006
  imu_gyro_noise_density: 0.0014
  imu_accel_random_walk: 0.001
  imu_gyro_random_walk: 0.0001
