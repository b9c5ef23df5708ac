#pragma once
// Ceres cost functions of the sliding window, all with analytic Jacobians (computed in the
// tangent space, lifted to the ambient pose parameters by poseLiftMatrix; see manifold.hpp).
// Residuals are whitened: r = S e with S^T S = Sigma^-1.
#include <memory>
#include <vector>

#include <ceres/sized_cost_function.h>
#include <ceres/cost_function.h>

#include "gvio/backend/manifold.hpp"
#include "gvio/backend/preintegration.hpp"
#include "gvio/core/camera.hpp"

namespace gvio {

// Upper-triangular S with S^T S = inverse(cov) (cov symmetric positive definite).
template <int N>
Eigen::Matrix<double, N, N> sqrtInformation(const Eigen::Matrix<double, N, N>& cov);

// Preintegrated IMU factor between states i and j (Forster et al. eq. 45), residual order
// (rotation, velocity, position), 9 dims. Parameters: pose_i (7), speed-bias_i (9),
// pose_j (7), speed-bias_j (9). The bias of state i corrects the preintegration to first
// order. Whitened by the preintegration covariance.
class ImuFactor final : public ceres::SizedCostFunction<9, 7, 9, 7, 9> {
 public:
  ImuFactor(std::shared_ptr<const ImuPreintegrator> preint, const Vec3& gravity_w);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  // Unwhitened residual (for tests and diagnostics).
  Vec9 rawResidual(double const* const* parameters) const;

 private:
  std::shared_ptr<const ImuPreintegrator> preint_;
  Vec3 g_w_;
  Mat9 sqrt_info_;
};

// Bias random walk between states i and j: r = S [(b_g,j - b_g,i); (b_a,j - b_a,i)] with
// Cov = diag(sigma_gw^2 dt, sigma_aw^2 dt). Parameters: speed-bias_i (9), speed-bias_j (9).
class BiasRandomWalkFactor final : public ceres::SizedCostFunction<6, 9, 9> {
 public:
  BiasRandomWalkFactor(double gyro_random_walk, double accel_random_walk, double dt);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Matrix<double, 6, 1> sqrt_info_diag_;
};

// Zero motion between states i and j (zero-velocity update, as OpenVINS' ZUPT): the platform
// stood still over [t_i, t_j], so the relative pose is the identity and v_j = 0:
//   r = [ (p_j - p_i) / sigma_p ; Log(R_i^T R_j) / sigma_rot ; v_j / sigma_v ]   (9 dims).
// Parameters: pose_i (7), pose_j (7), speed-bias_j (9). d r_R/dphi_i = -Jr^-1(r_R) R_j^T R_i,
// d r_R/dphi_j = Jr^-1(r_R) (as the IMU factor's rotation residual).
class ZeroMotionFactor final : public ceres::SizedCostFunction<9, 7, 7, 9> {
 public:
  ZeroMotionFactor(double sigma_p, double sigma_rot, double sigma_v);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double inv_p_, inv_rot_, inv_v_;
};

// Landmark: inverse depth rho along the unit bearing f_h of its host frame's left camera.
// Observation in camera `cam` (0 left, 1 right) of a target frame different from the host:
//   q = rho * p_c = R_cb R_wt^T (R_wh (R_bc0 f + rho t_bc0) + rho (t_wh - t_wt)) + rho t_cb,
//   r = S (pi(q) - z)        (pi is scale invariant, so the scaled point q projects as p_c).
// Parameters: host pose (7), target pose (7), inverse depth (1).
class ReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  ReprojectionFactor(const CameraModel* camera, const SE3& T_b_c0, const SE3& T_b_c,
                     const Vec3& bearing_h, const Vec2& uv, const Mat2& cov);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const CameraModel* camera_;
  SE3 T_b_c0_, T_c_b_;
  Vec3 f_h_;
  Vec2 z_;
  Mat2 sqrt_info_;
};

// ReprojectionFactor with the camera-IMU time offset td (Kalibr's t_imu = t_cam + td) as a
// fourth parameter (1). An image stamped t shows the scene at IMU time t + td, so at the
// state's time t the features were, to first order, at z - td * zdot (zdot: the feature's
// image velocity, px/s) and the host bearing at f_h - td * fdot_h (fdot_h: its bearing
// velocity, 1/s), as VINS-Fusion corrects its observations:
//   r(td) = S (pi(q(f_h - td fdot_h)) - (z - td zdot)).
// The velocities may depend linearly on the offset they correct for (zdot = zdot0 + td zdot1,
// fdot_h likewise: the mean velocity over [t, t + td] from backward and forward differences),
// which makes the corrections quadratic in td; residual and Jacobian are exact for that.
// With `right_offset` (an observation of the right camera) a fifth parameter dtr (1), the
// right camera's trigger delay after the left, shifts the observation by td + dtr instead.
class ReprojectionTdFactor final : public ceres::CostFunction {
 public:
  ReprojectionTdFactor(const CameraModel* camera, const SE3& T_b_c0, const SE3& T_b_c,
                       const Vec3& bearing_h, const Vec3& bearing_velocity_h, const Vec2& uv,
                       const Vec2& uv_velocity, const Mat2& cov, bool right_offset = false,
                       const Vec3& bearing_velocity_slope = Vec3::Zero(),
                       const Vec2& uv_velocity_slope = Vec2::Zero());
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const CameraModel* camera_;
  SE3 T_b_c0_, T_c_b_;
  Vec3 f_h_, fdot_h_, fdot1_;
  Vec2 z_, zdot_, zdot1_;
  Mat2 sqrt_info_;
  bool right_offset_;
};

// The host frame's own right-camera observation: q = R_c1c0 f + rho t_c1c0. Parameter:
// inverse depth (1). Constrains depth through the stereo baseline.
class StereoReprojectionFactor final : public ceres::SizedCostFunction<2, 1> {
 public:
  StereoReprojectionFactor(const CameraModel* camera_right, const SE3& T_c1_c0,
                           const Vec3& bearing_h, const Vec2& uv, const Mat2& cov);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const CameraModel* camera_;
  SE3 T_c1_c0_;
  Vec3 f_h_;
  Vec2 z_;
  Mat2 sqrt_info_;
};

// StereoReprojectionFactor with the time offset td as a second parameter (1) and, with
// `right_offset`, the right camera's trigger delay dtr as a third: the host's (left) bearing
// at f_h - td fdot_h, its right observation at z - (td + dtr) zdot (ReprojectionTdFactor).
// (Its members repeat ReprojectionTdFactor's, as the duplicates tool notes: the same
// observation data, for the host's own right camera: other parameter blocks and Jacobians.)
class StereoReprojectionTdFactor final : public ceres::CostFunction {
 public:
  StereoReprojectionTdFactor(const CameraModel* camera_right, const SE3& T_c1_c0,
                             const Vec3& bearing_h, const Vec3& bearing_velocity_h,
                             const Vec2& uv, const Vec2& uv_velocity, const Mat2& cov,
                             bool right_offset = false,
                             const Vec3& bearing_velocity_slope = Vec3::Zero(),
                             const Vec2& uv_velocity_slope = Vec2::Zero());
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const CameraModel* camera_;
  SE3 T_c1_c0_;
  Vec3 f_h_, fdot_h_, fdot1_;
  Vec2 z_, zdot_, zdot1_;
  Mat2 sqrt_info_;
  bool right_offset_;
};

// A prior on one scalar parameter: r = (x - mean) / sigma.
class ScalarPriorFactor final : public ceres::SizedCostFunction<1, 1> {
 public:
  ScalarPriorFactor(double mean, double sigma) : mean_(mean), inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double mean_, inv_sigma_;
};

// A linear(ized) prior on a set of pose / speed-bias blocks (paper eq. 11, first term):
//   r = r_m + J_m (x (-) x_bar),
// with J_m fixed at the linearization point x_bar (first-estimate Jacobians). `block_sizes`
// holds the ambient size of each block (7 pose, 9 speed-bias); J_m has one column per tangent
// dimension, blocks in the same order.
class LinearPriorFactor final : public ceres::CostFunction {
 public:
  LinearPriorFactor(const std::vector<int>& block_sizes,
                    const std::vector<std::vector<double>>& x_bar, const Eigen::VectorXd& r_m,
                    const Eigen::MatrixXd& J_m);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  // The tangent-space difference x (-) x_bar of all blocks, stacked.
  Eigen::VectorXd delta(double const* const* parameters) const;

 private:
  std::vector<int> sizes_;
  std::vector<int> offsets_;  // tangent offsets
  std::vector<std::vector<double>> x_bar_;
  Eigen::VectorXd r_m_;
  Eigen::MatrixXd J_m_;
};

}  // namespace gvio
