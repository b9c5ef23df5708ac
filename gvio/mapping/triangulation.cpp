#include "gvio/mapping/triangulation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

#include "gvio/core/triangulation.hpp"

namespace gvio {

bool stereoPointInformation(const StereoCalibration& calib, const Vec3& p_c0, const Mat2& sigma_obs,
                            const Mat2& sigma_pro, Mat3* H) {
  const SE3 T_c1_c0 = calib.T_c1_c0();
  Vec2 uv;
  Mat23 J_l, J_pi_r;
  if (!calib.camera(0).project(p_c0, &uv, &J_l)) return false;
  if (!calib.camera(1).project(T_c1_c0 * p_c0, &uv, &J_pi_r)) return false;
  const Mat23 J_r = J_pi_r * T_c1_c0.rotation();  // d pi_1(R p + t) / d p
  *H = J_l.transpose() * sigma_obs.inverse() * J_l + J_r.transpose() * sigma_pro.inverse() * J_r;
  return true;
}

Mat3 worldCovariance(const Mat3& H_c, const Mat3& R_w_c) {
  const Mat3 cov_c = H_c.ldlt().solve(Mat3::Identity());
  Mat3 cov_w = R_w_c * cov_c * R_w_c.transpose();
  return 0.5 * (cov_w + cov_w.transpose());
}

namespace {

// Gauss-Newton on r = [W_l (pi_0(p) - uv_l); W_r (pi_1(T p) - uv_r)], W = Sigma^-1/2.
bool refinePoint(const StereoCalibration& calib, const Vec2& uv_l, const Vec2& uv_r,
                 const Mat2& info_l, const Mat2& info_r, int iters, Vec3* p) {
  const SE3 T_c1_c0 = calib.T_c1_c0();
  const Mat3 R = T_c1_c0.rotation();
  for (int it = 0; it < iters; ++it) {
    Vec2 pl, pr;
    Mat23 J_l, J_r;
    if (!calib.camera(0).project(*p, &pl, &J_l)) return false;
    if (!calib.camera(1).project(T_c1_c0 * *p, &pr, &J_r)) return false;
    J_r = J_r * R;
    const Vec2 e_l = pl - uv_l, e_r = pr - uv_r;
    const Mat3 H = J_l.transpose() * info_l * J_l + J_r.transpose() * info_r * J_r;
    const Vec3 g = J_l.transpose() * info_l * e_l + J_r.transpose() * info_r * e_r;
    const Vec3 dp = -H.ldlt().solve(g);
    if (!dp.allFinite()) return false;
    *p += dp;
    if (dp.norm() < 1e-10 * p->norm()) break;
  }
  return p->allFinite();
}

}  // namespace

TriangulationStatus triangulateStereo(const StereoCalibration& calib, const Vec2& uv_l,
                                      const Vec2& uv_r, const Mat2& sigma_obs,
                                      const Mat2& sigma_pro, const TriangulationLimits& limits,
                                      StereoPoint* out) {
  Vec3 z_l, z_r;
  if (!calib.camera(0).unproject(uv_l, &z_l) || !calib.camera(1).unproject(uv_r, &z_r))
    return TriangulationStatus::kNoBearing;
  // The shared two-ray midpoint (gvio/core/triangulation.hpp) starts the refinement; a point
  // behind either camera is refused.
  double s0 = 0.0, s1 = 0.0;
  const SE3 T_c0_c1 = calib.T_c1_c0().inverse();
  if (!closestRayPoints(T_c0_c1, z_l, z_r, &s0, &s1) || !(s0 > 0.0) || !(s1 > 0.0))
    return TriangulationStatus::kRaysFailed;
  Vec3 p = 0.5 * (s0 * z_l + (T_c0_c1.translation() + s1 * (T_c0_c1.so3() * z_r)));
  const Mat2 info_l = sigma_obs.inverse(), info_r = sigma_pro.inverse();
  if (limits.refine_iters > 0 &&
      !refinePoint(calib, uv_l, uv_r, info_l, info_r, limits.refine_iters, &p))
    return TriangulationStatus::kRaysFailed;
  if (p.z() < limits.min_depth_m || p.z() > limits.max_depth_m)
    return TriangulationStatus::kDepthRange;
  Mat3 H;
  if (!stereoPointInformation(calib, p, sigma_obs, sigma_pro, &H))
    return TriangulationStatus::kRaysFailed;
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(H);
  const Vec3 ev = eig.eigenvalues();  // ascending
  if (!(ev(0) > 0.0) || ev(2) / ev(0) > limits.max_condition)
    return TriangulationStatus::kIllConditioned;
  const double sigma_max = 1.0 / std::sqrt(ev(0));
  if (sigma_max > limits.max_sigma_m || sigma_max > limits.max_rel_sigma * p.z())
    return TriangulationStatus::kIllConditioned;
  out->p_c0 = p;
  out->H_c0 = H;
  out->cov_c0 =
      eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  return TriangulationStatus::kOk;
}

void TriangulationCounts::add(TriangulationStatus s) {
  ++attempted;
  switch (s) {
    case TriangulationStatus::kOk:
      ++ok;
      break;
    case TriangulationStatus::kNoBearing:
      ++no_bearing;
      break;
    case TriangulationStatus::kRaysFailed:
      ++dlt_failed;
      break;
    case TriangulationStatus::kDepthRange:
      ++depth_range;
      break;
    case TriangulationStatus::kIllConditioned:
      ++ill_conditioned;
      break;
  }
}

TriangulationCounts& TriangulationCounts::operator+=(const TriangulationCounts& o) {
  attempted += o.attempted;
  ok += o.ok;
  no_bearing += o.no_bearing;
  dlt_failed += o.dlt_failed;
  depth_range += o.depth_range;
  ill_conditioned += o.ill_conditioned;
  return *this;
}

}  // namespace gvio
