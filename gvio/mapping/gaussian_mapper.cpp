#include "gvio/mapping/gaussian_mapper.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "gvio/mapping/gaussian_ply.hpp"

namespace gvio {

KeyframeStereo::KeyframeStereo(const MappingConfig& cfg, const FrontendConfig& fe,
                               const StereoCalibration& calib, const LearnedMatcherFactory& learned)
    : cfg_(cfg) {
  if (cfg.stride_px < 1) throw std::invalid_argument("mapping.stride_px must be >= 1");
  if (cfg.matcher != "dense" && cfg.matcher != "searaft")
    throw std::invalid_argument("mapping.matcher: expected dense or searaft, got '" + cfg.matcher +
                                "'");
  FrontendConfig fe_map = fe;
  if (cfg.dense_finest_scale >= 0) fe_map.dense.finest_scale = cfg.dense_finest_scale;
  matcher_ = makeStereoMatcher(cfg.matcher, fe_map, calib, learned);
  // The front-end's gates (eq. 7 and the uncertainty gate) with the mapping's depth range.
  VerifierConfig v = fe.verifier;
  v.depth_check = true;
  v.min_depth_m = cfg.min_depth_m;
  v.max_depth_m = cfg.max_depth_m;
  verifier_ = std::make_unique<StereoVerifier>(v, calib);
}

DenseStereoSamples KeyframeStereo::match(const cv::Mat& left, const cv::Mat& right) {
  if (left.size() != grid_size_) {
    grid_.clear();
    const int b = std::max(cfg_.border_px, 0);
    for (int y = b; y < left.rows - b; y += cfg_.stride_px)
      for (int x = b; x < left.cols - b; x += cfg_.stride_px) grid_.emplace_back(x, y);
    grid_size_ = left.size();
  }
  StereoImages images{left, right};
  const StereoMatches m = matcher_->match(images, grid_);
  DenseStereoSamples out;
  for (size_t i = 0; i < grid_.size(); ++i) {
    if (i >= m.valid.size() || !m.valid[i]) {
      out.verify.add(MatchVerdict::kInvalid);
      continue;
    }
    const double u = m.uncertainty.empty() ? -1.0 : m.uncertainty[i];
    const MatchVerdict v = verifier_->verify(grid_[i], m.uv_right[i], u);
    out.verify.add(v);
    if (v != MatchVerdict::kAccepted) continue;
    out.uv_l.push_back(grid_[i]);
    out.uv_r.push_back(m.uv_right[i]);
    out.sigma_hat.push_back(std::max(u, 0.0));
  }
  return out;
}

GaussianMapper::GaussianMapper(const MappingConfig& cfg, const FrontendConfig& fe,
                               const StereoCalibration& calib, const LearnedMatcherFactory& learned)
    : cfg_(cfg), calib_(calib), stereo_(cfg, fe, calib, learned), map_(cfg) {
  sigma_obs_px2_ = cfg.sigma_obs_px2 >= 0.0 ? cfg.sigma_obs_px2 : fe.covariance.sigma_obs_px2;
  lambda_px2_ = cfg.lambda_px2 >= 0.0 ? cfg.lambda_px2 : fe.covariance.lambda_px2;
  if (!fe.covariance.weighting && cfg.lambda_px2 < 0.0) lambda_px2_ = 0.0;
  if (!(sigma_obs_px2_ > 0.0)) throw std::invalid_argument("mapping: Sigma_obs must be > 0");
  limits_.min_depth_m = cfg.min_depth_m;
  limits_.max_depth_m = cfg.max_depth_m;
  limits_.max_sigma_m = cfg.max_sigma_m;
  limits_.max_rel_sigma = cfg.max_rel_sigma;
  limits_.max_condition = cfg.max_condition;
  limits_.refine_iters = cfg.refine_iters;
}

KeyframePoints GaussianMapper::triangulateKeyframe(const StereoFrame& frame, const SE3& T_w_b) {
  KeyframePoints kf;
  kf.frame_index = frame.index;
  kf.t = frame.t;
  kf.T_w_c0 = T_w_b * calib_.T_b_c(0);
  DenseStereoSamples st;
  {
    ScopedTimer timer(&timers_, "mapping.dense_stereo");
    st = stereo_.match(frame.left, frame.right);
  }
  ScopedTimer timer(&timers_, "mapping.triangulate");
  kf.verify = st.verify;
  // The colour of a sample is the mean over the stride x stride patch it stands for.
  cv::Mat patch_mean;
  frame.left.convertTo(patch_mean, CV_32F, 1.0 / 255.0);
  if (cfg_.stride_px > 1)
    cv::blur(patch_mean, patch_mean, cv::Size(cfg_.stride_px, cfg_.stride_px));
  const Mat2 S_obs = Mat2::Identity() * sigma_obs_px2_;
  const Mat3 R_w_c = kf.T_w_c0.rotation();
  for (size_t i = 0; i < st.uv_l.size(); ++i) {
    // Eq. 8: Sigma_pro = Sigma_obs + lambda sigma_hat^2 I.
    const Mat2 S_pro = S_obs + Mat2::Identity() * lambda_px2_ * st.sigma_hat[i] * st.sigma_hat[i];
    StereoPoint sp;
    const TriangulationStatus s =
        triangulateStereo(calib_, st.uv_l[i], st.uv_r[i], S_obs, S_pro, limits_, &sp);
    kf.triangulation.add(s);
    if (s != TriangulationStatus::kOk) continue;
    Mat23 J;
    Vec2 uv;
    calib_.camera(0).project(sp.p_c0, &uv, &J);
    const double px_per_m = std::sqrt(std::sqrt(std::abs((J * J.transpose()).determinant())));
    MapSample ms;
    ms.p_w = kf.T_w_c0 * sp.p_c0;
    ms.cov_w = worldCovariance(sp.H_c0, R_w_c);  // eq. 13
    const int x = static_cast<int>(std::lround(st.uv_l[i].x()));
    const int y = static_cast<int>(std::lround(st.uv_l[i].y()));
    ms.intensity = patch_mean.at<float>(y, x);
    ms.sigma_hat = st.sigma_hat[i];
    ms.footprint_m = cfg_.stride_px / std::max(px_per_m, 1e-9);
    ms.keyframe = frame.index;
    kf.uv_l.push_back(st.uv_l[i]);
    kf.points.push_back(sp);
    kf.samples.push_back(ms);
  }
  return kf;
}

void GaussianMapper::fuseInto(const KeyframePoints& kf, GaussianMap* map) {
  for (const MapSample& s : kf.samples) map->insert(s);
  map->enforceLimit();
}

void GaussianMapper::addKeyframe(const StereoFrame& frame, const SE3& T_w_b) {
  if (frame.left.empty() || frame.right.empty() || frame.left.type() != CV_8UC1 ||
      frame.right.size() != frame.left.size())
    throw std::invalid_argument("GaussianMapper::addKeyframe: frame " +
                                std::to_string(frame.index) + " lacks a CV_8UC1 stereo pair");
  const KeyframePoints kf = triangulateKeyframe(frame, T_w_b);
  {
    ScopedTimer timer(&timers_, "mapping.fuse");
    fuseInto(kf, &map_);
  }
  ++stats_.keyframes;
  stats_.verify += kf.verify;
  stats_.triangulation += kf.triangulation;
}

void GaussianMapper::writePly(const std::string& path) const {
  writeGaussianPly(path, map_.gaussians());
}

}  // namespace gvio
