#pragma once
// IMU synthesis from a SplineTrajectory: angular velocity and specific force in the IMU frame
// (= body frame, EuRoC), evaluated in closed form, plus white noise and bias random walks with
// the standard discretisation of the continuous densities (Kalibr's IMU noise model):
//   measurement white noise  sigma_d = sigma_c / sqrt(dt)
//   bias random walk step    sigma_b = sigma_bc * sqrt(dt)
#include <cstdint>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/io/dataset.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/sim/imu_errors.hpp"
#include "gvio/sim/trajectory.hpp"

namespace gvio::sim {

// Gravity in the world frame (DESIGN.md: -9.81 m/s^2 along world z).
inline Vec3 gravityWorld() { return Vec3(0.0, 0.0, -9.81); }

struct ImuSynthOptions {
  bool noise_free = false;  // no white noise, no random walk, zero initial biases
  // Initial biases are drawn from N(0, sigma^2) per axis (EuRoC's ADIS16448 shows gyro biases
  // of a few 1e-2 rad/s and accel biases of a few 1e-2 m/s^2); ignored when noise_free.
  double initial_gyro_bias_sigma = 0.01;   // rad/s
  double initial_accel_bias_sigma = 0.05;  // m/s^2
  // Scale, misalignment, g-sensitivity and bias steps (imu_errors.hpp); applied also when
  // noise_free (they are deterministic). The steps are part of the true biases.
  const ImuErrors* errors = nullptr;
};

struct ImuSynthResult {
  std::vector<ImuSample> samples;
  std::vector<Vec3> gyro_bias;   // true b_g at each sample (measurement = truth + b + noise)
  std::vector<Vec3> accel_bias;  // true b_a at each sample (random walk + bias steps)
};

// The noise-free measurement at one instant (IMU = body frame):
//   gyro  = omega_b
//   accel = R_w_b^T (a_w - g_w)
ImuSample idealImu(const SplineTrajectory& traj, TimeNs t);

// Samples at t0, t0 + dt, ... <= t1 with dt = round(1e9 / rate_hz) ns. `noise` gives the
// densities (its rate_hz is not used; the sampling rate is `rate_hz`).
ImuSynthResult synthesizeImu(const SplineTrajectory& traj, TimeNs t0, TimeNs t1, double rate_hz,
                             const ImuCalibration& noise, bool noise_free, uint64_t seed,
                             const ImuSynthOptions& options = {});

// Ground-truth states at the IMU samples' times (pose, velocity, biases), for the EuRoC CSV.
std::vector<GroundTruthState> groundTruthStates(const SplineTrajectory& traj,
                                                const ImuSynthResult& imu);

}  // namespace gvio::sim
