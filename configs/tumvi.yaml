# gvio preset for TUM-VI, the exported 512x512 16-bit ASL sequences (dataset-<seq>_512_16/mav0).
# Only the keys that differ from the defaults are listed; every other key keeps the default
# shown in configs/euroc.yaml. Change any with --set key=value.
dataset:
  format: tumvi
  calibration: calib/tumvi_512_camchain.yaml  # the published 512x512 Kalibr calibration (KB4)
  # IMU noise: TUM-VI's official BMI160 values (its kalibr_imu_chain.yaml, also quoted by
  # ORB-SLAM3 as "(TUM)"), not DM-VIO's deliberately inflated ones.
  imu_gyro_noise_density: 0.00016
  imu_gyro_random_walk: 2.2e-5
  imu_accel_noise_density: 0.0028
  imu_accel_random_walk: 0.00086
