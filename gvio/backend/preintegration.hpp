#pragma once
// On-manifold IMU preintegration (Forster et al., "On-Manifold Preintegration for Real-Time
// Visual-Inertial Odometry", TRO 2017). Integrates gyro/accel samples between two frames into
// relative motion increments (dR, dv, dp) expressed in the first body frame, with their 9x9
// covariance (order: rotation, velocity, position) and first-order bias Jacobians.
//
// Integration scheme: MIDPOINT. Over each sample interval [t_k, t_k+1] the measurements are
// averaged, w = (w_k + w_k+1)/2 - b_g, a = (a_k + a_k+1)/2 - b_a, the rotation is advanced by
// Exp(w dt), and the acceleration is rotated by the rotation at the middle of the interval,
// dR_k Exp(w dt/2). See docs/preintegration.md for the error-state propagation (A, B) this
// uses for the covariance and the bias Jacobians.
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/core/lie.hpp"
#include "gvio/core/measurements.hpp"
#include "gvio/core/time.hpp"

namespace gvio {

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

// Bias-corrected increments for a bias b = b_lin + db (Forster eq. 44).
struct PreintegratedDelta {
  Mat3 dR = Mat3::Identity();
  Vec3 dv = Vec3::Zero();
  Vec3 dp = Vec3::Zero();
};

class ImuPreintegrator {
 public:
  ImuPreintegrator() = default;
  // bias_g / bias_a: the linearization point of the bias (held fixed while integrating).
  ImuPreintegrator(const ImuCalibration& calib, const Vec3& bias_g, const Vec3& bias_a);

  // Appends a sample. The first sample only opens the interval; each later one integrates
  // the interval since the previous sample. Samples must be strictly increasing in time
  // (a sample not after the last one is ignored and returns false).
  bool add(const ImuSample& s);
  // Appends all samples of `next` (whose first sample must coincide with this one's last),
  // re-integrated with this preintegrator's bias: the concatenation of two intervals.
  void append(const ImuPreintegrator& next);
  // Re-integrates all stored samples about a new bias linearization point.
  void reintegrate(const Vec3& bias_g, const Vec3& bias_a);

  double dt() const { return dt_; }
  TimeNs t0() const { return samples_.empty() ? 0 : samples_.front().t; }
  TimeNs t1() const { return samples_.empty() ? 0 : samples_.back().t; }
  const Mat3& dR() const { return dR_; }
  const Vec3& dv() const { return dv_; }
  const Vec3& dp() const { return dp_; }
  const Mat9& covariance() const { return cov_; }
  const Vec3& biasG() const { return bg_; }
  const Vec3& biasA() const { return ba_; }
  const Mat3& J_R_bg() const { return J_R_bg_; }
  const Mat3& J_v_bg() const { return J_v_bg_; }
  const Mat3& J_v_ba() const { return J_v_ba_; }
  const Mat3& J_p_bg() const { return J_p_bg_; }
  const Mat3& J_p_ba() const { return J_p_ba_; }
  const std::vector<ImuSample>& samples() const { return samples_; }
  const ImuCalibration& calibration() const { return calib_; }

  // First-order bias correction (Forster eq. 44) for biases (bias_g, bias_a).
  PreintegratedDelta corrected(const Vec3& bias_g, const Vec3& bias_a) const;

 private:
  void integrate(const ImuSample& s0, const ImuSample& s1);
  void resetDeltas();

  ImuCalibration calib_;
  Vec3 bg_ = Vec3::Zero(), ba_ = Vec3::Zero();
  std::vector<ImuSample> samples_;
  double dt_ = 0.0;
  Mat3 dR_ = Mat3::Identity();
  Vec3 dv_ = Vec3::Zero(), dp_ = Vec3::Zero();
  Mat9 cov_ = Mat9::Zero();
  Mat3 J_R_bg_ = Mat3::Zero(), J_v_bg_ = Mat3::Zero(), J_v_ba_ = Mat3::Zero();
  Mat3 J_p_bg_ = Mat3::Zero(), J_p_ba_ = Mat3::Zero();
};

// Linear interpolation of an IMU sample at time t between a and b (a.t <= t <= b.t).
ImuSample interpolateImu(const ImuSample& a, const ImuSample& b, TimeNs t);

// The samples covering [t0, t1], with interpolated samples exactly at t0 and t1. Returns an
// empty vector when the buffer does not cover the interval.
std::vector<ImuSample> imuSamplesBetween(const std::vector<ImuSample>& buffer, TimeNs t0,
                                         TimeNs t1);

}  // namespace gvio
