#include "gvio/backend/preintegration.hpp"

#include <algorithm>

namespace gvio {

ImuPreintegrator::ImuPreintegrator(const ImuCalibration& calib, const Vec3& bias_g,
                                   const Vec3& bias_a)
    : calib_(calib), bg_(bias_g), ba_(bias_a) {}

void ImuPreintegrator::resetDeltas() {
  dt_ = 0.0;
  dR_.setIdentity();
  dv_.setZero();
  dp_.setZero();
  cov_.setZero();
  J_R_bg_.setZero();
  J_v_bg_.setZero();
  J_v_ba_.setZero();
  J_p_bg_.setZero();
  J_p_ba_.setZero();
}

bool ImuPreintegrator::add(const ImuSample& s) {
  if (!samples_.empty()) {
    if (s.t <= samples_.back().t) return false;
    integrate(samples_.back(), s);
  }
  samples_.push_back(s);
  return true;
}

void ImuPreintegrator::append(const ImuPreintegrator& next) {
  const auto& ns = next.samples();
  size_t start = 0;
  if (!samples_.empty() && !ns.empty() && ns.front().t <= samples_.back().t) start = 1;
  for (size_t i = start; i < ns.size(); ++i) add(ns[i]);
}

void ImuPreintegrator::reintegrate(const Vec3& bias_g, const Vec3& bias_a) {
  bg_ = bias_g;
  ba_ = bias_a;
  resetDeltas();
  for (size_t i = 1; i < samples_.size(); ++i) integrate(samples_[i - 1], samples_[i]);
}

// One midpoint step. Error state (dphi, dv, dp) with dR_true = dR Exp(dphi); see
// docs/preintegration.md for the derivation of A (9x9) and B (9x6).
void ImuPreintegrator::integrate(const ImuSample& s0, const ImuSample& s1) {
  const double dt = nsToSec(s1.t - s0.t);
  const Vec3 w = 0.5 * (s0.gyro + s1.gyro) - bg_;
  const Vec3 a = 0.5 * (s0.accel + s1.accel) - ba_;

  const Mat3 R_step = so3::exp(w * dt);
  const Mat3 R_half_step = so3::exp(0.5 * w * dt);
  const Mat3 Jr_step = so3::rightJacobian(w * dt);
  const Mat3 Jr_half = so3::rightJacobian(0.5 * w * dt);
  const Mat3 R_half = dR_ * R_half_step;  // rotation at the middle of the interval
  const Vec3 acc = R_half * a;            // acceleration in the first body frame
  const Mat3 Ra_hat = R_half * so3::hat(a);

  // d(acc)/d(dphi) and d(acc)/d(gyro noise).
  const Mat3 dacc_dphi = -Ra_hat * R_half_step.transpose();
  const Mat3 dacc_dng = -Ra_hat * Jr_half * (0.5 * dt);

  Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity();
  Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
  A.block<3, 3>(0, 0) = R_step.transpose();
  A.block<3, 3>(3, 0) = dacc_dphi * dt;
  A.block<3, 3>(6, 0) = 0.5 * dt * dt * dacc_dphi;
  A.block<3, 3>(6, 3) = Mat3::Identity() * dt;
  B.block<3, 3>(0, 0) = Jr_step * dt;
  B.block<3, 3>(3, 0) = dacc_dng * dt;
  B.block<3, 3>(3, 3) = R_half * dt;
  B.block<3, 3>(6, 0) = 0.5 * dt * dt * dacc_dng;
  B.block<3, 3>(6, 3) = 0.5 * dt * dt * R_half;

  // Discrete noise of one sample: Cov = density^2 / dt (Forster eq. 47).
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  const double dt_q = std::max(dt, 1e-9);
  Q.block<3, 3>(0, 0) =
      Mat3::Identity() * (calib_.gyro_noise_density * calib_.gyro_noise_density / dt_q);
  Q.block<3, 3>(3, 3) =
      Mat3::Identity() * (calib_.accel_noise_density * calib_.accel_noise_density / dt_q);
  cov_ = A * cov_ * A.transpose() + B * Q * B.transpose();

  // Bias Jacobians: a bias change acts like minus a constant measurement noise.
  const Mat3 dacc_dbg = -Ra_hat * (R_half_step.transpose() * J_R_bg_ - Jr_half * (0.5 * dt));
  J_p_bg_ += J_v_bg_ * dt + 0.5 * dt * dt * dacc_dbg;
  J_p_ba_ += J_v_ba_ * dt - 0.5 * dt * dt * R_half;
  J_v_bg_ += dacc_dbg * dt;
  J_v_ba_ -= R_half * dt;
  J_R_bg_ = R_step.transpose() * J_R_bg_ - Jr_step * dt;

  dp_ += dv_ * dt + 0.5 * dt * dt * acc;
  dv_ += acc * dt;
  dR_ = so3::normalize(dR_ * R_step);
  dt_ += dt;
}

PreintegratedDelta ImuPreintegrator::corrected(const Vec3& bias_g, const Vec3& bias_a) const {
  const Vec3 dbg = bias_g - bg_;
  const Vec3 dba = bias_a - ba_;
  PreintegratedDelta d;
  d.dR = dR_ * so3::exp(J_R_bg_ * dbg);
  d.dv = dv_ + J_v_bg_ * dbg + J_v_ba_ * dba;
  d.dp = dp_ + J_p_bg_ * dbg + J_p_ba_ * dba;
  return d;
}

ImuSample interpolateImu(const ImuSample& a, const ImuSample& b, TimeNs t) {
  if (b.t == a.t) return a;
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  ImuSample out;
  out.t = t;
  out.gyro = (1.0 - s) * a.gyro + s * b.gyro;
  out.accel = (1.0 - s) * a.accel + s * b.accel;
  return out;
}

std::vector<ImuSample> imuSamplesBetween(const std::vector<ImuSample>& buffer, TimeNs t0,
                                         TimeNs t1) {
  std::vector<ImuSample> out;
  if (buffer.empty() || t1 <= t0 || buffer.front().t > t0 || buffer.back().t < t1) return out;
  // First sample with t > t0.
  auto it = std::upper_bound(buffer.begin(), buffer.end(), t0,
                             [](TimeNs t, const ImuSample& s) { return t < s.t; });
  out.push_back(interpolateImu(*(it - 1), it == buffer.end() ? *(it - 1) : *it, t0));
  for (; it != buffer.end() && it->t < t1; ++it) out.push_back(*it);
  if (it == buffer.end()) {
    if (buffer.back().t == t1) out.push_back(buffer.back());
    return out.back().t == t1 ? out : std::vector<ImuSample>{};
  }
  out.push_back(interpolateImu(*(it - 1), *it, t1));
  return out;
}

}  // namespace gvio
