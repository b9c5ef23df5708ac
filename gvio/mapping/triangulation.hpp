#pragma once
// Stereo triangulation with propagated covariance (paper section "Uncertainty Propagation to
// 3D Gaussian Mapping", eq. 12-13).
//   Start: the two-ray midpoint of gvio/core/triangulation.hpp (the one every module uses).
//   Refinement: a few Gauss-Newton steps on the covariance-weighted reprojection error, so
//   the estimate is the maximum-likelihood point whose covariance H^-1 describes (the midpoint
//   weighs both views algebraically, which is not what eq. 12 assumes when Sigma_pro != Sigma_obs).
//   Eq. 12: H = J_l^T Sigma_obs^-1 J_l + J_r^T Sigma_pro^-1 J_r, J the 2x3 projection
//   Jacobians w.r.t. the point in the left frame (distortion included; the right one chained
//   through R_c1_c0). Eq. 13: Sigma_w = (R_w_c H R_w_c^T)^-1 = R_w_c H^-1 R_w_c^T.
#include "gvio/core/calibration.hpp"
#include "gvio/core/lie.hpp"

namespace gvio {

// Eq. 12 at p_c0. False if the point does not project into either camera model's domain.
bool stereoPointInformation(const StereoCalibration& calib, const Vec3& p_c0, const Mat2& sigma_obs,
                            const Mat2& sigma_pro, Mat3* H);

// Eq. 13: world covariance from the left-camera information and the camera orientation.
Mat3 worldCovariance(const Mat3& H_c, const Mat3& R_w_c);

enum class TriangulationStatus : uint8_t {
  kOk = 0,
  kNoBearing,       // a pixel could not be unprojected
  kRaysFailed,       // parallel rays or behind a camera
  kDepthRange,      // z outside [min_depth, max_depth]
  kIllConditioned,  // H near singular, sigma too large (tiny parallax)
};

struct TriangulationLimits {
  double min_depth_m = 0.0;
  double max_depth_m = 1e9;
  double max_sigma_m = 1e9;    // sqrt of the largest covariance eigenvalue
  double max_rel_sigma = 1e9;  // that sigma divided by the depth
  double max_condition = 1e12;
  int refine_iters = 2;
};

struct StereoPoint {
  Vec3 p_c0 = Vec3::Zero();
  Mat3 H_c0 = Mat3::Zero();    // eq. 12, left camera frame
  Mat3 cov_c0 = Mat3::Zero();  // H^-1
};

// Pixels uv_l (left) and uv_r (right) -> point, information and covariance in camera 0.
TriangulationStatus triangulateStereo(const StereoCalibration& calib, const Vec2& uv_l,
                                      const Vec2& uv_r, const Mat2& sigma_obs,
                                      const Mat2& sigma_pro, const TriangulationLimits& limits,
                                      StereoPoint* out);

struct TriangulationCounts {
  int attempted = 0;
  int ok = 0;
  int no_bearing = 0;
  int dlt_failed = 0;
  int depth_range = 0;
  int ill_conditioned = 0;
  void add(TriangulationStatus s);
  TriangulationCounts& operator+=(const TriangulationCounts& o);
};

}  // namespace gvio
