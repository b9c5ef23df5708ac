#include "gvio/mapping/gaussian_mapper.hpp"

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "gvio/mapping/gaussian_ply.hpp"
#include "gvio/mapping/image_metrics.hpp"
#include "gvio/mapping/splat_renderer.hpp"

namespace gvio {

KeyframeStereo::KeyframeStereo(const MappingConfig& cfg, const FrontendConfig& fe,
                               const StereoCalibration& calib, const LearnedMatcherFactory& learned)
    : cfg_(cfg) {
  validateMappingConfig(cfg);
  if (cfg.matcher != "dense" && cfg.matcher != "searaft")
    throw std::invalid_argument("mapping.matcher: expected dense or searaft, got '" + cfg.matcher +
                                "'");
  FrontendConfig fe_map = fe;
  if (cfg.dense_finest_scale >= 0) fe_map.dense.finest_scale = cfg.dense_finest_scale;
  if (cfg.dense_var_refine_iters >= 0) fe_map.dense.var_refine_iters = cfg.dense_var_refine_iters;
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
  // (KeyframeStereo, constructed first, has validated cfg.)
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
  if (cfg.photometric_image_scale < 1.0)
    refine_cam_ = std::make_unique<ScaledCamera>(calib.camera(0), cfg.photometric_image_scale);
  else
    refine_cam_ = calib.camera(0).clone();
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
  if (cfg_.photometric_iters > 0) keepImage(frame, kf.T_w_c0);
  refined_.clear();  // the map changed: an earlier refinement no longer applies
  refinement_.done = false;
}

void GaussianMapper::keepImage(const StereoFrame& frame, const SE3& T_w_c0) {
  const int seen = keyframes_seen_++;
  if (seen % keep_every_ != 0) return;
  KeptImage k{frame.index, T_w_c0, cv::Mat()};
  if (refine_cam_->width() != frame.left.cols || refine_cam_->height() != frame.left.rows)
    cv::resize(frame.left, k.image, cv::Size(refine_cam_->width(), refine_cam_->height()), 0, 0,
               cv::INTER_AREA);
  else
    k.image = frame.left.clone();  // the frame's pixels may be reused by the reader
  kept_.push_back(std::move(k));
  if (static_cast<int>(kept_.size()) <= cfg_.photometric_keyframes) return;
  // Full: keep every second one (those whose keyframe count is a multiple of 2 keep_every_).
  std::vector<KeptImage> thinned;
  for (size_t i = 0; i < kept_.size(); i += 2) thinned.push_back(std::move(kept_[i]));
  kept_.swap(thinned);
  keep_every_ *= 2;
}

namespace {
double meanPsnr(const SplatRenderer& r, const std::vector<Gaussian>& gs,
                const std::vector<RefineView>& views) {
  double s = 0.0;
  for (const RefineView& v : views) s += psnr(r.render(gs, *v.camera, v.T_w_c).image, v.image);
  return views.empty() ? 0.0 : s / views.size();
}
}  // namespace

const MapRefinement& GaussianMapper::refine() {
  ScopedTimer timer(&timers_, "mapping.refine");
  const auto t0 = std::chrono::steady_clock::now();
  MapRefinement& r = refinement_;
  r = MapRefinement{};
  r.keyframes_kept = static_cast<int>(kept_.size());
  r.keyframes_seen = keyframes_seen_;
  r.image_width = refine_cam_->width();
  r.image_height = refine_cam_->height();
  std::vector<Gaussian> gs = map_.gaussians();
  if (cfg_.photometric_iters <= 0 || kept_.empty() || gs.empty()) return r;
  std::vector<RefineView> views;
  for (const KeptImage& k : kept_) views.push_back(RefineView{k.image, refine_cam_.get(), k.T_w_c0});
  const SplatRenderer renderer(cfg_);
  r.psnr_before_db = meanPsnr(renderer, gs, views);
  const std::vector<Mat3> prior = map_.meanCovariances();
  r.stats = refinePhotometric(&gs, views, cfg_, &prior);
  r.psnr_after_db = meanPsnr(renderer, gs, views);
  refined_ = std::move(gs);
  r.done = true;
  r.total_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::vector<Gaussian> GaussianMapper::gaussians() const {
  return refinement_.done ? refined_ : map_.gaussians();
}

void GaussianMapper::writePly(const std::string& path) const {
  writeGaussianPly(path, gaussians());
}

}  // namespace gvio
