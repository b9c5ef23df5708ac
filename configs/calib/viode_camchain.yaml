# VIODE (Minoda et al., RA-L 2021) stereo rig in Kalibr camchain form, for configs/viode.yaml.
# From the dataset's public VINS-Fusion calibration (kminoda/VIODE calibration_files/, commit
# bbe2b89 for the zero distortion): both cameras PINHOLE fx = fy = 376, cx = 376, cy = 240,
# 752x480, no distortion; body_T_cam0 rotation [[0,0,1],[1,0,0],[0,1,0]], t = 0; body_T_cam1
# the same rotation, t = (0, 0.05, 0): a 0.05 m baseline along camera +x. The body is the IMU
# frame (x forward along the optical axis, y right, z down). Simulated: the values are exact.
cam0:
  T_imu_cam:
  - [0.0, 0.0, 1.0, 0.0]
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  intrinsics: [376.0, 376.0, 376.0, 240.0]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_imu_cam:
  - [0.0, 0.0, 1.0, 0.0]
  - [1.0, 0.0, 0.0, 0.05]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  intrinsics: [376.0, 376.0, 376.0, 240.0]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
