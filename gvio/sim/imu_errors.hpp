#pragma once
// Deterministic errors of a consumer MEMS IMU (`gvio sim --imu-errors LEVEL`), applied on top
// of imu_synth's white noise and bias random walk (docs/simulator.md, "IMU errors"):
//   gyro  = (I + S_g) M_g w + G_g f + b_g(t) + n_g
//   accel = (I + S_a) M_a f         + b_a(t) + n_a
// w: true angular velocity, f = R_w_b^T (a_w - g): true specific force (both in the body =
// IMU frame). S = diag(s): scale-factor errors. M: non-orthogonal sensing axes, row i the unit
// axis of sensor i, normalize(e_i + sum_{j != i} m_ij e_j); M_a lower-triangular (the
// accelerometer's x axis defines the frame, its y axis lies in the x-y plane), M_g full (the
// gyro triad is also misaligned against the accelerometers). G_g: g-sensitivity (rad/s per
// m/s^2). b(t) = random-walk bias + the sum of the bias steps at or before t.
#include <cstdint>
#include <string>
#include <vector>

#include "gvio/core/lie.hpp"
#include "gvio/core/time.hpp"
#include "gvio/core/measurements.hpp"

namespace gvio::sim {

// Which terms --imu-errors draws (`--imu-error-terms scale,misalignment,gsensitivity,steps`).
struct ImuErrorTerms {
  bool scale = true;
  bool misalignment = true;
  bool g_sensitivity = true;
  bool bias_steps = true;
};
// Throws std::invalid_argument naming the bad item.
ImuErrorTerms parseImuErrorTerms(const std::string& list);
std::string toString(const ImuErrorTerms& terms);  // "scale,misalignment,..." or "none"

struct BiasStep {
  TimeNs t = 0;                 // the bias jumps here: samples at or after t carry it
  Vec3 d_gyro = Vec3::Zero();   // rad/s
  Vec3 d_accel = Vec3::Zero();  // m/s^2
};

struct ImuErrors {
  double level = 0.0;
  Vec3 scale_g = Vec3::Zero(), scale_a = Vec3::Zero();        // diagonals of S_g, S_a
  Mat3 axes_g = Mat3::Identity(), axes_a = Mat3::Identity();  // M_g, M_a
  Mat3 g_sens = Mat3::Zero();                                 // G_g
  std::vector<BiasStep> steps;                                // increasing t

  bool any() const;
  Mat3 gyroMatrix() const { return (Mat3::Identity() + Mat3(scale_g.asDiagonal())) * axes_g; }
  Mat3 accelMatrix() const { return (Mat3::Identity() + Mat3(scale_a.asDiagonal())) * axes_a; }
  // Sum of the steps at or before t.
  void stepBias(TimeNs t, Vec3* gyro, Vec3* accel) const;
  // Replaces the ideal measurement (gyro = w, accel = f) by the one with the deterministic
  // errors (scale, axes, g-sensitivity; not the biases).
  void apply(ImuSample* s) const;
  // YAML lines (no header) for mav0/truth/calibration.yaml.
  std::string yaml() const;
};

// The values at LEVEL 1 (a poor consumer MEMS IMU); everything scales linearly with `level`
// in [0, 1]: |s_i| ~ U(1%, 2%), |m_ij| ~ U(0.5, 1) deg, |G_ij| ~ U(0.05, 0.1) deg/s per g, all
// with random signs; bias steps at t0 + U(10, 30) s, then every U(10, 30) s, of 0.02 rad/s
// (gyro) and 0.2 m/s^2 (accel) in random directions. Deterministic in the seed (its own
// stream: level 0 leaves the IMU exactly as without errors).
struct ImuErrorLevelOne {
  static constexpr double kScaleMin = 0.01, kScaleMax = 0.02;
  static constexpr double kMisalignMinDeg = 0.5, kMisalignMaxDeg = 1.0;
  static constexpr double kGSensMinDegPerSPerG = 0.05, kGSensMaxDegPerSPerG = 0.1;
  static constexpr double kStepIntervalMinS = 10.0, kStepIntervalMaxS = 30.0;
  static constexpr double kGyroStep = 0.02;  // rad/s
  static constexpr double kAccelStep = 0.2;  // m/s^2
};
ImuErrors makeImuErrors(double level, const ImuErrorTerms& terms, uint64_t seed, TimeNs t0,
                        TimeNs t1);

}  // namespace gvio::sim
