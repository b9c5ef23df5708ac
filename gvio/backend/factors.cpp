#include "gvio/backend/factors.hpp"

#include <Eigen/Cholesky>

namespace gvio {

template <int N>
Eigen::Matrix<double, N, N> sqrtInformation(const Eigen::Matrix<double, N, N>& cov) {
  using MatN = Eigen::Matrix<double, N, N>;
  const MatN sym = 0.5 * (cov + cov.transpose());
  const MatN info = sym.inverse();
  // info = L L^T, S = L^T: ||S e||^2 = e^T info e.
  Eigen::LLT<MatN> llt(0.5 * (info + info.transpose()));
  return llt.matrixL().transpose();
}
template Eigen::Matrix<double, 2, 2> sqrtInformation<2>(const Eigen::Matrix<double, 2, 2>&);
template Eigen::Matrix<double, 9, 9> sqrtInformation<9>(const Eigen::Matrix<double, 9, 9>&);

namespace {

using Mat96 = Eigen::Matrix<double, 9, 6>;
using Mat99 = Eigen::Matrix<double, 9, 9>;

// Writes J6 * L into a row-major (rows x 7) Ceres Jacobian block.
template <int Rows>
void writeLifted(const Eigen::Matrix<double, Rows, 6>& J6, const double* pose, double* out) {
  Eigen::Map<Eigen::Matrix<double, Rows, 7, Eigen::RowMajor>>{out} = J6 * poseLiftMatrix(pose);
}

}  // namespace

// ------------------------------------------------------------------------------ ImuFactor

ImuFactor::ImuFactor(std::shared_ptr<const ImuPreintegrator> preint, const Vec3& gravity_w)
    : preint_(std::move(preint)), g_w_(gravity_w) {
  Mat9 cov = preint_->covariance();
  // Guard against a degenerate (e.g. zero-length) interval.
  cov += Mat9::Identity() * 1e-12;
  sqrt_info_ = sqrtInformation<9>(cov);
}

Vec9 ImuFactor::rawResidual(double const* const* parameters) const {
  double r[9];
  const double* params[4] = {parameters[0], parameters[1], parameters[2], parameters[3]};
  // Evaluate whitened, then unwhiten (only used off the hot path).
  Evaluate(params, r, nullptr);
  return sqrt_info_.triangularView<Eigen::Upper>().solve(Eigen::Map<Vec9>(r));
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals,
                         double** jacobians) const {
  const SE3 T_i = poseFromParams(parameters[0]);
  const SE3 T_j = poseFromParams(parameters[2]);
  const Eigen::Map<const Vec9> sb_i(parameters[1]);
  const Eigen::Map<const Vec9> sb_j(parameters[3]);
  const Mat3 R_i = T_i.rotation(), R_j = T_j.rotation();
  const Mat3 Rt_i = R_i.transpose();
  const Vec3 v_i = sb_i.head<3>(), v_j = sb_j.head<3>();
  const Vec3 bg_i = sb_i.segment<3>(3), ba_i = sb_i.tail<3>();
  const double dt = preint_->dt();

  const PreintegratedDelta d = preint_->corrected(bg_i, ba_i);
  const Mat3 E = d.dR.transpose() * Rt_i * R_j;
  const Vec3 r_R = so3::log(E);
  const Vec3 dv_w = v_j - v_i - g_w_ * dt;
  const Vec3 dp_w = T_j.translation() - T_i.translation() - v_i * dt - 0.5 * g_w_ * dt * dt;
  Vec9 r;
  r.segment<3>(0) = r_R;
  r.segment<3>(3) = Rt_i * dv_w - d.dv;
  r.segment<3>(6) = Rt_i * dp_w - d.dp;
  Eigen::Map<Vec9>{residuals} = sqrt_info_ * r;
  if (!jacobians) return true;

  const Mat3 Jr_inv = so3::rightJacobianInv(r_R);
  if (jacobians[0]) {
    Mat96 J = Mat96::Zero();
    J.block<3, 3>(0, 3) = -Jr_inv * R_j.transpose() * R_i;
    J.block<3, 3>(3, 3) = so3::hat(Rt_i * dv_w);
    J.block<3, 3>(6, 0) = -Rt_i;
    J.block<3, 3>(6, 3) = so3::hat(Rt_i * dp_w);
    writeLifted<9>(sqrt_info_ * J, parameters[0], jacobians[0]);
  }
  if (jacobians[1]) {
    Mat99 J = Mat99::Zero();
    const Vec3 dbg = bg_i - preint_->biasG();
    J.block<3, 3>(0, 3) = -Jr_inv * E.transpose() *
                          so3::rightJacobian(preint_->J_R_bg() * dbg) * preint_->J_R_bg();
    J.block<3, 3>(3, 0) = -Rt_i;
    J.block<3, 3>(3, 3) = -preint_->J_v_bg();
    J.block<3, 3>(3, 6) = -preint_->J_v_ba();
    J.block<3, 3>(6, 0) = -Rt_i * dt;
    J.block<3, 3>(6, 3) = -preint_->J_p_bg();
    J.block<3, 3>(6, 6) = -preint_->J_p_ba();
    Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>>{jacobians[1]} = sqrt_info_ * J;
  }
  if (jacobians[2]) {
    Mat96 J = Mat96::Zero();
    J.block<3, 3>(0, 3) = Jr_inv;
    J.block<3, 3>(6, 0) = Rt_i;
    writeLifted<9>(sqrt_info_ * J, parameters[2], jacobians[2]);
  }
  if (jacobians[3]) {
    Mat99 J = Mat99::Zero();
    J.block<3, 3>(3, 0) = Rt_i;
    Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>>{jacobians[3]} = sqrt_info_ * J;
  }
  return true;
}

// --------------------------------------------------------------------- BiasRandomWalkFactor

BiasRandomWalkFactor::BiasRandomWalkFactor(double gyro_random_walk, double accel_random_walk,
                                           double dt) {
  const double s_dt = std::sqrt(std::max(dt, 1e-6));
  sqrt_info_diag_.head<3>().setConstant(1.0 / (gyro_random_walk * s_dt));
  sqrt_info_diag_.tail<3>().setConstant(1.0 / (accel_random_walk * s_dt));
}

bool BiasRandomWalkFactor::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const Eigen::Map<const Vec9> sb_i(parameters[0]);
  const Eigen::Map<const Vec9> sb_j(parameters[1]);
  Eigen::Map<Eigen::Matrix<double, 6, 1>>{residuals} =
      sqrt_info_diag_.cwiseProduct(sb_j.tail<6>() - sb_i.tail<6>());
  if (!jacobians) return true;
  for (int k = 0; k < 2; ++k) {
    if (!jacobians[k]) continue;
    Eigen::Map<Eigen::Matrix<double, 6, 9, Eigen::RowMajor>> J(jacobians[k]);
    J.setZero();
    J.block<6, 6>(0, 3) = (k == 0 ? -1.0 : 1.0) * sqrt_info_diag_.asDiagonal().toDenseMatrix();
  }
  return true;
}

// ------------------------------------------------------------------------ ZeroMotionFactor

ZeroMotionFactor::ZeroMotionFactor(double sigma_p, double sigma_rot, double sigma_v)
    : inv_p_(1.0 / sigma_p), inv_rot_(1.0 / sigma_rot), inv_v_(1.0 / sigma_v) {}

bool ZeroMotionFactor::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  const SE3 T_i = poseFromParams(parameters[0]);
  const SE3 T_j = poseFromParams(parameters[1]);
  const Eigen::Map<const Vec9> sb_j(parameters[2]);
  const Mat3 R_ij = T_i.rotation().transpose() * T_j.rotation();
  const Vec3 r_R = so3::log(R_ij);
  Eigen::Map<Vec9> r(residuals);
  r.head<3>() = inv_p_ * (T_j.translation() - T_i.translation());
  r.segment<3>(3) = inv_rot_ * r_R;
  r.tail<3>() = inv_v_ * sb_j.head<3>();
  if (!jacobians) return true;
  const Mat3 Jr_inv = so3::rightJacobianInv(r_R);
  for (int k = 0; k < 2; ++k) {
    if (!jacobians[k]) continue;
    Mat96 J = Mat96::Zero();
    J.block<3, 3>(0, 0) = (k == 0 ? -inv_p_ : inv_p_) * Mat3::Identity();
    J.block<3, 3>(3, 3) =
        k == 0 ? Mat3(-inv_rot_ * Jr_inv * R_ij.transpose()) : Mat3(inv_rot_ * Jr_inv);
    writeLifted<9>(J, parameters[k], jacobians[k]);
  }
  if (jacobians[2]) {
    Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>> J(jacobians[2]);
    J.setZero();
    J.block<3, 3>(6, 0) = inv_v_ * Mat3::Identity();
  }
  return true;
}

// ----------------------------------------------------------------------- ReprojectionFactor

ReprojectionFactor::ReprojectionFactor(const CameraModel* camera, const SE3& T_b_c0,
                                       const SE3& T_b_c, const Vec3& bearing_h, const Vec2& uv,
                                       const Mat2& cov)
    : camera_(camera),
      T_b_c0_(T_b_c0),
      T_c_b_(T_b_c.inverse()),
      f_h_(bearing_h),
      z_(uv),
      sqrt_info_(sqrtInformation<2>(cov)) {}

namespace {

// The reprojection residual of ReprojectionFactor for a given host bearing f_h and
// observation z; Jacobians (any may be null) for the host pose, the target pose, the inverse
// depth and (dr_df, 2x3) the host bearing.
bool evaluateReprojection(const CameraModel& camera, const SE3& T_b_c0, const SE3& T_c_b,
                          const Vec3& f_h, const Vec2& z, const Mat2& sqrt_info,
                          double const* const* parameters, double* residuals, double* j_host,
                          double* j_target, double* j_rho, Mat23* dr_df) {
  const SE3 T_w_h = poseFromParams(parameters[0]);
  const SE3 T_w_t = poseFromParams(parameters[1]);
  const double rho = parameters[2][0];
  const Mat3 R_wh = T_w_h.rotation(), R_wt = T_w_t.rotation();
  const Mat3 R_cb = T_c_b.rotation();
  const Mat3 R_ct = R_cb * R_wt.transpose();  // world -> target camera rotation

  const Vec3 a = T_b_c0.so3() * f_h + rho * T_b_c0.translation();  // scaled host body pt
  const Vec3 dt_w = T_w_h.translation() - T_w_t.translation();
  const Vec3 w = R_wh * a + rho * dt_w;
  const Vec3 g = R_wt.transpose() * w;
  const Vec3 q = R_cb * g + rho * T_c_b.translation();

  const bool want = j_host || j_target || j_rho || dr_df;
  Vec2 uv;
  Mat23 Jpi;
  Eigen::Map<Vec2> res(residuals);
  if (!camera.project(q, &uv, want ? &Jpi : nullptr)) {
    // Behind the camera or outside the model: no information (removed by the outlier step).
    res.setZero();
    if (j_host) std::fill(j_host, j_host + 14, 0.0);
    if (j_target) std::fill(j_target, j_target + 14, 0.0);
    if (j_rho) std::fill(j_rho, j_rho + 2, 0.0);
    if (dr_df) dr_df->setZero();
    return true;
  }
  res = sqrt_info * (uv - z);
  if (!want) return true;

  const Mat23 SJ = sqrt_info * Jpi;
  if (j_host) {
    Eigen::Matrix<double, 3, 6> dq;
    dq.leftCols<3>() = R_ct * rho;
    dq.rightCols<3>() = -R_ct * R_wh * so3::hat(a);
    writeLifted<2>(SJ * dq, parameters[0], j_host);
  }
  if (j_target) {
    Eigen::Matrix<double, 3, 6> dq;
    dq.leftCols<3>() = -R_ct * rho;
    dq.rightCols<3>() = R_cb * so3::hat(g);
    writeLifted<2>(SJ * dq, parameters[1], j_target);
  }
  if (j_rho) {
    const Vec3 dq_drho = R_ct * (R_wh * T_b_c0.translation() + dt_w) + T_c_b.translation();
    Eigen::Map<Vec2>{j_rho} = SJ * dq_drho;
  }
  if (dr_df) *dr_df = SJ * R_ct * R_wh * T_b_c0.rotation();
  return true;
}

}  // namespace

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  return evaluateReprojection(*camera_, T_b_c0_, T_c_b_, f_h_, z_, sqrt_info_, parameters,
                              residuals, jacobians ? jacobians[0] : nullptr,
                              jacobians ? jacobians[1] : nullptr,
                              jacobians ? jacobians[2] : nullptr, nullptr);
}

// --------------------------------------------------------------------- ReprojectionTdFactor

ReprojectionTdFactor::ReprojectionTdFactor(const CameraModel* camera, const SE3& T_b_c0,
                                           const SE3& T_b_c, const Vec3& bearing_h,
                                           const Vec3& bearing_velocity_h, const Vec2& uv,
                                           const Vec2& uv_velocity, const Mat2& cov,
                                           bool right_offset, const Vec3& bearing_velocity_slope,
                                           const Vec2& uv_velocity_slope)
    : camera_(camera),
      T_b_c0_(T_b_c0),
      T_c_b_(T_b_c.inverse()),
      f_h_(bearing_h),
      fdot_h_(bearing_velocity_h),
      fdot1_(bearing_velocity_slope),
      z_(uv),
      zdot_(uv_velocity),
      zdot1_(uv_velocity_slope),
      sqrt_info_(sqrtInformation<2>(cov)),
      right_offset_(right_offset) {
  set_num_residuals(2);
  *mutable_parameter_block_sizes() = right_offset ? std::vector<int32_t>{7, 7, 1, 1, 1}
                                                  : std::vector<int32_t>{7, 7, 1, 1};
}

bool ReprojectionTdFactor::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const double td = parameters[3][0];
  const double td_obs = right_offset_ ? td + parameters[4][0] : td;
  const bool want_td = jacobians && (jacobians[3] || (right_offset_ && jacobians[4]));
  // Velocities at this offset (linear in td), corrections td * velocity.
  const Vec3 fdot = fdot_h_ + td * fdot1_;
  const Vec2 zdot = zdot_ + td * zdot1_;
  Mat23 dr_df;
  evaluateReprojection(*camera_, T_b_c0_, T_c_b_, f_h_ - td * fdot, z_ - td_obs * zdot,
                       sqrt_info_, parameters, residuals, jacobians ? jacobians[0] : nullptr,
                       jacobians ? jacobians[1] : nullptr, jacobians ? jacobians[2] : nullptr,
                       want_td ? &dr_df : nullptr);
  if (want_td) {
    // A point that does not project has no information (residual and Jacobians zero).
    const bool none = Eigen::Map<const Vec2>(residuals).isZero(0.0) && dr_df.isZero(0.0);
    // d(td_obs * zdot)/d td = zdot + td_obs * zdot1; d(td * fdot)/d td = fdot + td * fdot1.
    const Vec2 d_td_obs = none ? Vec2::Zero() : Vec2(sqrt_info_ * (zdot + td_obs * zdot1_));
    if (jacobians[3])
      Eigen::Map<Vec2>{jacobians[3]} =
          none ? Vec2::Zero() : Vec2(-dr_df * (fdot + td * fdot1_) + d_td_obs);
    if (right_offset_ && jacobians[4])
      Eigen::Map<Vec2>{jacobians[4]} = none ? Vec2::Zero() : Vec2(sqrt_info_ * zdot);
  }
  return true;
}

// ------------------------------------------------------------------ StereoReprojectionFactor

StereoReprojectionFactor::StereoReprojectionFactor(const CameraModel* camera_right,
                                                   const SE3& T_c1_c0, const Vec3& bearing_h,
                                                   const Vec2& uv, const Mat2& cov)
    : camera_(camera_right),
      T_c1_c0_(T_c1_c0),
      f_h_(bearing_h),
      z_(uv),
      sqrt_info_(sqrtInformation<2>(cov)) {}

bool StereoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  const double rho = parameters[0][0];
  const Vec3 q = T_c1_c0_.so3() * f_h_ + rho * T_c1_c0_.translation();
  Vec2 uv;
  Mat23 Jpi;
  Eigen::Map<Vec2> res(residuals);
  if (!camera_->project(q, &uv, jacobians ? &Jpi : nullptr)) {
    res.setZero();
    if (jacobians && jacobians[0]) std::fill(jacobians[0], jacobians[0] + 2, 0.0);
    return true;
  }
  res = sqrt_info_ * (uv - z_);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Vec2>{jacobians[0]} = sqrt_info_ * Jpi * T_c1_c0_.translation();
  }
  return true;
}

// --------------------------------------------------------------- StereoReprojectionTdFactor

StereoReprojectionTdFactor::StereoReprojectionTdFactor(const CameraModel* camera_right,
                                                       const SE3& T_c1_c0,
                                                       const Vec3& bearing_h,
                                                       const Vec3& bearing_velocity_h,
                                                       const Vec2& uv, const Vec2& uv_velocity,
                                                       const Mat2& cov, bool right_offset,
                                                       const Vec3& bearing_velocity_slope,
                                                       const Vec2& uv_velocity_slope)
    : camera_(camera_right),
      T_c1_c0_(T_c1_c0),
      f_h_(bearing_h),
      fdot_h_(bearing_velocity_h),
      fdot1_(bearing_velocity_slope),
      z_(uv),
      zdot_(uv_velocity),
      zdot1_(uv_velocity_slope),
      sqrt_info_(sqrtInformation<2>(cov)),
      right_offset_(right_offset) {
  set_num_residuals(2);
  *mutable_parameter_block_sizes() =
      right_offset ? std::vector<int32_t>{1, 1, 1} : std::vector<int32_t>{1, 1};
}

bool StereoReprojectionTdFactor::Evaluate(double const* const* parameters, double* residuals,
                                          double** jacobians) const {
  const double rho = parameters[0][0];
  const double td = parameters[1][0];
  const double dtr = right_offset_ ? parameters[2][0] : 0.0;
  const int nb = right_offset_ ? 3 : 2;
  const Mat3 R = T_c1_c0_.rotation();
  const Vec3 fdot = fdot_h_ + td * fdot1_;
  const Vec2 zdot = zdot_ + td * zdot1_;
  const double td_obs = td + dtr;
  const Vec3 q = R * (f_h_ - td * fdot) + rho * T_c1_c0_.translation();
  Vec2 uv;
  Mat23 Jpi;
  Eigen::Map<Vec2> res(residuals);
  if (!camera_->project(q, &uv, jacobians ? &Jpi : nullptr)) {
    res.setZero();
    for (int k = 0; jacobians && k < nb; ++k)
      if (jacobians[k]) std::fill(jacobians[k], jacobians[k] + 2, 0.0);
    return true;
  }
  res = sqrt_info_ * (uv - (z_ - td_obs * zdot));
  if (!jacobians) return true;
  const Mat23 SJ = sqrt_info_ * Jpi;
  if (jacobians[0]) Eigen::Map<Vec2>{jacobians[0]} = SJ * T_c1_c0_.translation();
  if (jacobians[1])
    Eigen::Map<Vec2>{jacobians[1]} =
        -SJ * R * (fdot + td * fdot1_) + sqrt_info_ * (zdot + td_obs * zdot1_);
  if (right_offset_ && jacobians[2]) Eigen::Map<Vec2>{jacobians[2]} = sqrt_info_ * zdot;
  return true;
}

// ------------------------------------------------------------------------ ScalarPriorFactor

bool ScalarPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  residuals[0] = (parameters[0][0] - mean_) * inv_sigma_;
  if (jacobians && jacobians[0]) jacobians[0][0] = inv_sigma_;
  return true;
}

// ------------------------------------------------------------------------ LinearPriorFactor

LinearPriorFactor::LinearPriorFactor(const std::vector<int>& block_sizes,
                                     const std::vector<std::vector<double>>& x_bar,
                                     const Eigen::VectorXd& r_m, const Eigen::MatrixXd& J_m)
    : sizes_(block_sizes), x_bar_(x_bar), r_m_(r_m), J_m_(J_m) {
  int off = 0;
  for (int s : sizes_) {
    mutable_parameter_block_sizes()->push_back(s);
    offsets_.push_back(off);
    off += (s == kPoseSize) ? kPoseDof : s;
  }
  set_num_residuals(static_cast<int>(r_m_.size()));
}

Eigen::VectorXd LinearPriorFactor::delta(double const* const* parameters) const {
  Eigen::VectorXd dx(J_m_.cols());
  for (size_t k = 0; k < sizes_.size(); ++k) {
    if (sizes_[k] == kPoseSize) {
      dx.segment<6>(offsets_[k]) = poseMinus(parameters[k], x_bar_[k].data());
    } else {
      for (int i = 0; i < sizes_[k]; ++i) dx[offsets_[k] + i] = parameters[k][i] - x_bar_[k][i];
    }
  }
  return dx;
}

bool LinearPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const Eigen::VectorXd dx = delta(parameters);
  const int m = num_residuals();
  Eigen::Map<Eigen::VectorXd>{residuals, m} = r_m_ + J_m_ * dx;
  if (!jacobians) return true;
  for (size_t k = 0; k < sizes_.size(); ++k) {
    if (!jacobians[k]) continue;
    if (sizes_[k] == kPoseSize) {
      // d(x (-) x_bar)/d(perturbation): I for translation, Jr^-1(dphi) for rotation.
      Mat6 D = Mat6::Identity();
      D.block<3, 3>(3, 3) = so3::rightJacobianInv(dx.segment<3>(offsets_[k] + 3));
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>>{jacobians[k], m, 7} =
          J_m_.middleCols<6>(offsets_[k]) * D * poseLiftMatrix(parameters[k]);
    } else {
      using MatR = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      Eigen::Map<MatR>{jacobians[k], m, sizes_[k]} = J_m_.middleCols(offsets_[k], sizes_[k]);
    }
  }
  return true;
}

}  // namespace gvio
