#pragma once
// Stereo-inertial rig calibration: two cameras with their camera-to-body extrinsics and the
// IMU noise model. Readers for EuRoC's per-sensor `sensor.yaml` and Kalibr's camchain/imu YAML.
#include <memory>
#include <string>

#include "gvio/core/camera.hpp"
#include "gvio/core/lie.hpp"

namespace gvio {

struct ImuCalibration {
  // Continuous-time densities, as Kalibr and EuRoC give them.
  double gyro_noise_density = 1.6968e-04;   // rad / s / sqrt(Hz)
  double gyro_random_walk = 1.9393e-05;     // rad / s^2 / sqrt(Hz)
  double accel_noise_density = 2.0000e-3;   // m / s^2 / sqrt(Hz)
  double accel_random_walk = 3.0000e-3;     // m / s^3 / sqrt(Hz)
  double rate_hz = 200.0;
  SE3 T_b_i;  // IMU to body (identity for EuRoC: the body frame is the IMU frame)
};

class StereoCalibration {
 public:
  StereoCalibration() = default;
  StereoCalibration(std::shared_ptr<const CameraModel> cam0, std::shared_ptr<const CameraModel> cam1,
                    const SE3& T_b_c0, const SE3& T_b_c1, double rate_hz = 20.0);

  const CameraModel& camera(int i) const { return *cams_[i]; }
  std::shared_ptr<const CameraModel> cameraPtr(int i) const { return cams_[i]; }
  const SE3& T_b_c(int i) const { return T_b_c_[i]; }
  // Maps points of the left camera into the right camera: p_c1 = T_c1_c0 * p_c0.
  SE3 T_c1_c0() const { return T_b_c_[1].inverse() * T_b_c_[0]; }
  double baseline() const { return T_c1_c0().translation().norm(); }
  // Essential matrix of paper eq. 7: z_l^T E z_r = 0 for unit bearings z_l (left camera)
  // and z_r (right camera) of the same point; E = [t_c0_c1]x R_c0_c1.
  Mat3 essential() const;
  double rate_hz() const { return rate_hz_; }
  bool valid() const { return cams_[0] && cams_[1]; }

 private:
  std::shared_ptr<const CameraModel> cams_[2];
  SE3 T_b_c_[2];
  double rate_hz_ = 20.0;
};

struct RigCalibration {
  StereoCalibration stereo;
  ImuCalibration imu;
};

// EuRoC/ASL: reads `<dir>/cam0/sensor.yaml`, `<dir>/cam1/sensor.yaml`, `<dir>/imu0/sensor.yaml`
// (dir = the mav0 folder). T_BS of each sensor is sensor-to-body. Throws std::runtime_error
// naming the file and the field that is missing or malformed.
RigCalibration readEurocCalibration(const std::string& mav0_dir);
// Single files, for tools and tests.
std::shared_ptr<const CameraModel> readEurocCameraYaml(const std::string& path, SE3* T_b_c,
                                                       double* rate_hz = nullptr);
ImuCalibration readEurocImuYaml(const std::string& path);

// Kalibr: camchain (`T_cam_imu` = IMU to camera, or `T_imu_cam` = camera to IMU, both
// accepted) and the imu YAML (`imu0:` block with the four noise values and update_rate).
StereoCalibration readKalibrCamchain(const std::string& path);
ImuCalibration readKalibrImu(const std::string& path);

// Kalibr-format writers (T_cam_imu per camera; imu0 block), read back exactly by the readers
// above (17 significant digits).
void writeKalibrCamchain(const std::string& path, const StereoCalibration& stereo);
void writeKalibrImu(const std::string& path, const ImuCalibration& imu);

// Writes a sensor.yaml exactly in EuRoC's layout (used by the simulator).
void writeEurocCameraYaml(const std::string& path, const CameraModel& cam, const SE3& T_b_c,
                          double rate_hz, const std::string& comment);
void writeEurocImuYaml(const std::string& path, const ImuCalibration& imu);

// The published EuRoC MAV stereo rig and ADIS16448 IMU (from the dataset's sensor.yaml).
RigCalibration eurocRig();

}  // namespace gvio
