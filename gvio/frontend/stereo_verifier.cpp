#include "gvio/frontend/stereo_verifier.hpp"

#include <cmath>
#include <stdexcept>

namespace gvio {

double epipolarResidual(const Mat3& E, const Vec3& z_l, const Vec3& z_r, bool normalized) {
  const Vec3 n = E * z_r;  // normal of the epipolar plane through z_r (up to |t|)
  const double r = std::abs(z_l.dot(n));
  if (!normalized) return r;
  const double nn = n.norm();
  return nn > 1e-12 ? r / (nn * z_l.norm()) : 0.0;
}

const char* verdictName(MatchVerdict v) {
  switch (v) {
    case MatchVerdict::kAccepted:
      return "accepted";
    case MatchVerdict::kInvalid:
      return "invalid";
    case MatchVerdict::kRejectedUncertainty:
      return "uncertainty";
    case MatchVerdict::kRejectedEpipolar:
      return "epipolar";
    case MatchVerdict::kRejectedDepth:
      return "depth";
  }
  return "?";
}

void VerifyCounts::add(MatchVerdict v) {
  ++checked;
  switch (v) {
    case MatchVerdict::kAccepted:
      ++accepted;
      break;
    case MatchVerdict::kInvalid:
      ++invalid;
      break;
    case MatchVerdict::kRejectedUncertainty:
      ++rejected_uncertainty;
      break;
    case MatchVerdict::kRejectedEpipolar:
      ++rejected_epipolar;
      break;
    case MatchVerdict::kRejectedDepth:
      ++rejected_depth;
      break;
  }
}

VerifyCounts& VerifyCounts::operator+=(const VerifyCounts& o) {
  checked += o.checked;
  accepted += o.accepted;
  invalid += o.invalid;
  rejected_uncertainty += o.rejected_uncertainty;
  rejected_epipolar += o.rejected_epipolar;
  rejected_depth += o.rejected_depth;
  return *this;
}

StereoVerifier::StereoVerifier(const VerifierConfig& cfg, const StereoCalibration& calib)
    : cfg_(cfg), calib_(calib) {
  if (!calib_.valid()) throw std::invalid_argument("StereoVerifier: stereo calibration missing");
  if (cfg.mode == "none") {
  } else if (cfg.mode == "uncertainty") {
    use_uncertainty_ = true;
  } else if (cfg.mode == "uncertainty+epipolar") {
    use_uncertainty_ = use_epipolar_ = true;
  } else {
    throw std::invalid_argument("frontend.verifier.mode: unknown mode '" + cfg.mode +
                                "' (expected none, uncertainty or uncertainty+epipolar)");
  }
  T_c0_c1_ = calib_.T_c1_c0().inverse();
  E_ = calib_.essential();
}

MatchVerdict StereoVerifier::verify(const Vec2& uv_l, const Vec2& uv_r, double uncertainty,
                                    double* residual) const {
  if (residual) *residual = -1.0;
  if (!uv_l.allFinite() || !uv_r.allFinite()) return MatchVerdict::kInvalid;
  if (use_uncertainty_ && uncertainty >= 0.0 && uncertainty >= cfg_.eps_net)
    return MatchVerdict::kRejectedUncertainty;
  return verifyGeometry(uv_l, uv_r, residual);
}

MatchVerdict StereoVerifier::verifyGeometry(const Vec2& uv_l, const Vec2& uv_r,
                                            double* residual) const {
  if (residual) *residual = -1.0;
  const bool depth = cfg_.depth_check && cfg_.mode != "none";
  if (!use_epipolar_ && !depth) return MatchVerdict::kAccepted;
  Vec3 z_l, z_r;
  if (!calib_.camera(0).unproject(uv_l, &z_l) || !calib_.camera(1).unproject(uv_r, &z_r))
    return MatchVerdict::kInvalid;
  if (use_epipolar_) {
    const double r = epipolarResidual(E_, z_l, z_r, cfg_.normalize_epipolar);
    if (residual) *residual = r;
    if (r > cfg_.eps_geo) return MatchVerdict::kRejectedEpipolar;
  }
  if (depth) {
    Vec3 p;
    if (!triangulateMidpoint(T_c0_c1_, z_l, z_r, &p) || p.z() < cfg_.min_depth_m ||
        p.z() > cfg_.max_depth_m)
      return MatchVerdict::kRejectedDepth;
  }
  return MatchVerdict::kAccepted;
}

}  // namespace gvio
