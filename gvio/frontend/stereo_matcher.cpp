#include "gvio/frontend/stereo_matcher.hpp"

#include <stdexcept>

#include "gvio/frontend/dense_sampling.hpp"
#include "gvio/frontend/lucas_kanade.hpp"

namespace gvio {

KltStereoMatcher::KltStereoMatcher(const KltConfig& cfg, const StereoCalibration& calib,
                                   double init_depth_m, int pyr_levels)
    : cfg_(cfg), calib_(calib), init_depth_m_(init_depth_m), levels_(pyr_levels) {
  if (init_depth_m_ > 0.0 && !calib_.valid())
    throw std::invalid_argument("KltStereoMatcher: depth initial guess needs a calibration");
}

StereoMatches KltStereoMatcher::match(const StereoImages& im, const std::vector<Vec2>& uv_left) {
  StereoMatches m;
  const size_t n = uv_left.size();
  m.uv_right.assign(n, Vec2::Zero());
  m.valid.assign(n, 0);
  if (n == 0) return m;
  auto enough = [&](const Pyramid* p) { return p && lkPyramidLevels(*p) >= levels_ + 1; };
  const bool reuse = enough(im.left_pyr) && enough(im.right_pyr);
  const Pyramid lp = reuse ? Pyramid() : buildPyramid(im.left, cfg_, levels_);
  const Pyramid rp = reuse ? Pyramid() : buildPyramid(im.right, cfg_, levels_);
  const Pyramid& L = reuse ? *im.left_pyr : lp;
  const Pyramid& R = reuse ? *im.right_pyr : rp;
  std::vector<cv::Point2f> pts(n), init(n);
  const SE3 T_c1_c0 = calib_.valid() ? calib_.T_c1_c0() : SE3();
  for (size_t i = 0; i < n; ++i) {
    pts[i] = cv::Point2f(static_cast<float>(uv_left[i].x()), static_cast<float>(uv_left[i].y()));
    init[i] = pts[i];
    Vec3 z;
    Vec2 g;
    if (init_depth_m_ > 0.0 && calib_.camera(0).unproject(uv_left[i], &z) &&
        calib_.camera(1).project(T_c1_c0 * (init_depth_m_ * z / z.z()), &g) &&
        calib_.camera(1).inImage(g))
      init[i] = cv::Point2f(static_cast<float>(g.x()), static_cast<float>(g.y()));
  }
  const KltResult r = trackKlt(L, R, pts, &init, cfg_, 1.0, levels_);
  for (size_t i = 0; i < n; ++i) {
    m.uv_right[i] = Vec2(r.pts[i].x, r.pts[i].y);
    m.valid[i] = r.ok[i];
  }
  return m;
}

StereoMatches DenseStereoMatcher::match(const StereoImages& im, const std::vector<Vec2>& uv_left) {
  StereoMatches m;
  if (uv_left.empty()) return m;
  flow_->computeWithUncertainty(im.left, im.right, &last_flow_, &last_sigma_hat_);
  sampleDenseMatches(last_flow_, last_sigma_hat_, uv_left, &m.uv_right, &m.uncertainty, &m.valid);
  return m;
}

std::unique_ptr<StereoMatcher> makeStereoMatcher(const std::string& name,
                                                 const FrontendConfig& cfg,
                                                 const StereoCalibration& calib,
                                                 const LearnedMatcherFactory& learned) {
  if (name == "klt") {
    KltConfig k = cfg.klt;
    if (cfg.stereo.klt_win_px > 0) k.win_px = cfg.stereo.klt_win_px;
    return std::make_unique<KltStereoMatcher>(k, calib, cfg.stereo.klt_init_depth_m,
                                              cfg.stereo.klt_pyr_levels);
  }
  if (name == "dense") return std::make_unique<DenseStereoMatcher>(cfg.dense);
  if (name == "searaft") {
    std::unique_ptr<StereoMatcher> m = learned ? learned(cfg, calib) : nullptr;
    if (!m)
      throw std::runtime_error(
          "SEA-RAFT matcher not built/weights not found (frontend.stereo.matcher=searaft); "
          "build gvio/learned with LibTorch and install the weights, or use klt or dense");
    return m;
  }
  throw std::invalid_argument("frontend.stereo.matcher: unknown matcher '" + name +
                              "' (expected klt, dense or searaft)");
}

}  // namespace gvio
