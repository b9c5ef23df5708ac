#pragma once
// Geometric verification of stereo matches (paper eq. 7): an uncertainty gate
// sigma_hat < eps_net, then the epipolar check |z_l^T E z_r| <= eps_geo on unit bearings
// from the calibrated (distorted) camera models, then an optional depth range check.
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/core/lie.hpp"
#include "gvio/core/triangulation.hpp"  // triangulateMidpoint: the depth gate's point
#include "gvio/frontend/frontend_config.hpp"

namespace gvio {

// Eq. 7's residual |z_l^T E z_r|. normalized: divided by |E z_r|, i.e. the sine of the angle
// between z_l and the epipolar plane of z_r, so that eps_geo is an angle (rad) independent of
// the baseline's length (|E z_r| = |t| sin(angle(t, R z_r)) ~ |t| for forward rays).
double epipolarResidual(const Mat3& E, const Vec3& z_l, const Vec3& z_r, bool normalized);

enum class MatchVerdict : uint8_t {
  kAccepted = 0,
  kInvalid,              // the matcher failed, or a bearing could not be computed
  kRejectedUncertainty,  // sigma_hat >= eps_net
  kRejectedEpipolar,     // residual > eps_geo
  kRejectedDepth,        // triangulated depth outside [min_depth_m, max_depth_m]
};
const char* verdictName(MatchVerdict v);

struct VerifyCounts {
  int checked = 0;
  int accepted = 0;
  int invalid = 0;
  int rejected_uncertainty = 0;
  int rejected_epipolar = 0;
  int rejected_depth = 0;
  void add(MatchVerdict v);
  VerifyCounts& operator+=(const VerifyCounts& o);
};

class StereoVerifier {
 public:
  StereoVerifier(const VerifierConfig& cfg, const StereoCalibration& calib);

  // Runs the stages that cfg.mode enables (and the depth check when enabled and mode is not
  // "none"). uncertainty < 0 means "none" and skips the gate. residual (optional) gets the
  // epipolar residual (-1 where not computed).
  MatchVerdict verify(const Vec2& uv_l, const Vec2& uv_r, double uncertainty,
                      double* residual = nullptr) const;
  // Geometric stages only (for temporally tracked right observations, which have no sigma).
  MatchVerdict verifyGeometry(const Vec2& uv_l, const Vec2& uv_r, double* residual = nullptr) const;

  const Mat3& essential() const { return E_; }

 private:
  VerifierConfig cfg_;
  StereoCalibration calib_;
  SE3 T_c0_c1_;
  Mat3 E_;
  bool use_uncertainty_ = false;
  bool use_epipolar_ = false;
};

}  // namespace gvio
