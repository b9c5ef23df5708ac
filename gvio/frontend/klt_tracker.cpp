#include "gvio/frontend/klt_tracker.hpp"

#include "gvio/frontend/lucas_kanade.hpp"

#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gvio {

Pyramid buildPyramid(const cv::Mat& img, const KltConfig& cfg, int levels, int win_px) {
  if (img.empty() || img.type() != CV_8UC1)
    throw std::invalid_argument("buildPyramid: expected a non-empty CV_8UC1 image");
  Pyramid pyr;
  cv::Mat src = img;
  if (cfg.normalize_brightness) {
    // Affine map to mean 128, std 48: removes a global gain and offset between images.
    cv::Scalar mean, stddev;
    cv::meanStdDev(img, mean, stddev);
    const double a = 48.0 / std::max(stddev[0], 1.0);
    img.convertTo(src, CV_8UC1, a, 128.0 - a * mean[0]);
  }
  const int win = win_px > 0 ? win_px : std::max(cfg.win_px, cfg.retry_win_px);
  const int pad = lkPaddingFor(win);  // room for gvio's Lucas-Kanade kernel
  // gvio's kernel takes its gradients from the images; OpenCV's reads derivative images.
  cv::buildOpticalFlowPyramid(src, pyr, cv::Size(pad, pad),
                              levels < 0 ? cfg.pyr_levels : levels,
                              /*withDerivatives=*/cfg.impl == "opencv");
  return pyr;
}

namespace {

// One forward + backward pass with a `win` x `win` window over the points `idx` of pts.
void trackPass(const Pyramid& from, const Pyramid& to, const std::vector<cv::Point2f>& pts,
               const std::vector<cv::Point2f>* init, const std::vector<size_t>& idx, int win_px,
               const KltConfig& cfg, double border, int L, KltResult* r) {
  const size_t n = idx.size();
  if (n == 0) return;
  std::vector<cv::Point2f> p0(n), p1(n);
  for (size_t k = 0; k < n; ++k) {
    p0[k] = pts[idx[k]];
    p1[k] = init ? (*init)[idx[k]] : pts[idx[k]];
  }
  std::vector<uint8_t> st_fw, st_bw;
  // Backward pass from the result, starting at the original points: they are the answer
  // when the track is right, so one pyramid level above the base suffices (a wrong track
  // does not come back within fb_max_px either way) and costs half of a full pass.
  std::vector<cv::Point2f> back = p0;
  // buildPyramid pads for every kernel; lucasKanadePyr refuses a pyramid padded too little.
  if (cfg.impl == "gvio") {
    LkParams lk;
    lk.win_px = win_px, lk.max_level = L, lk.max_iters = cfg.max_iters, lk.eps = cfg.eps,
    lk.min_eig = cfg.min_eig, lk.use_initial = init != nullptr;
    lk.gain_compensation = cfg.gain_compensation;
    lucasKanadePyr(from, to, p0, &p1, &st_fw, lk);
    lk.max_level = std::min(1, L), lk.use_initial = true;
    lucasKanadePyr(to, from, p1, &back, &st_bw, lk);
  } else {
    if (cfg.gain_compensation)
      throw std::invalid_argument("frontend.klt.gain_compensation needs frontend.klt.impl=gvio");
    const cv::Size win(win_px, win_px);
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, cfg.max_iters,
                                cfg.eps);
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(from, to, p0, p1, st_fw, err, win, L, term,
                             init ? cv::OPTFLOW_USE_INITIAL_FLOW : 0, cfg.min_eig);
    cv::calcOpticalFlowPyrLK(to, from, p1, back, st_bw, err, win, std::min(1, L), term,
                             cv::OPTFLOW_USE_INITIAL_FLOW, cfg.min_eig);
  }
  const cv::Mat& base = to[0];
  const double w = base.cols, h = base.rows;
  for (size_t k = 0; k < n; ++k) {
    const size_t i = idx[k];
    r->pts[i] = p1[k];
    if (!st_fw[k] || !st_bw[k]) continue;
    const cv::Point2f d = back[k] - p0[k];
    r->fb_err[i] = std::sqrt(d.x * d.x + d.y * d.y);
    const cv::Point2f& p = p1[k];
    const bool inside = p.x >= border && p.y >= border && p.x <= w - 1 - border &&
                        p.y <= h - 1 - border;
    r->ok[i] = inside && r->fb_err[i] <= cfg.fb_max_px;
  }
}

}  // namespace

KltResult trackKlt(const Pyramid& from, const Pyramid& to, const std::vector<cv::Point2f>& pts,
                   const std::vector<cv::Point2f>* init, const KltConfig& cfg, double border,
                   int levels) {
  const int L = levels < 0 ? cfg.pyr_levels : levels;
  KltResult r;
  const size_t n = pts.size();
  r.ok.assign(n, 0);
  r.fb_err.assign(n, std::numeric_limits<float>::infinity());
  r.pts = init ? *init : pts;
  if (n == 0) return r;
  if (from.empty() || to.empty()) throw std::invalid_argument("trackKlt: empty pyramid");
  if (init && init->size() != n) throw std::invalid_argument("trackKlt: init size mismatch");
  std::vector<size_t> idx(n);
  for (size_t i = 0; i < n; ++i) idx[i] = i;
  trackPass(from, to, pts, init, idx, cfg.win_px, cfg, border, L, &r);
  if (cfg.retry_win_px > cfg.win_px) {
    // Cascade: the points the small window lost get a second chance with the wide one.
    std::vector<size_t> lost;
    for (size_t i = 0; i < n; ++i)
      if (!r.ok[i]) lost.push_back(i);
    trackPass(from, to, pts, init, lost, cfg.retry_win_px, cfg, border, L, &r);
  }
  return r;
}

bool predictRotated(const CameraModel& cam, const Mat3& R_ck_ckm1, const Vec2& uv_km1,
                    Vec2* uv_k) {
  Vec3 z;
  if (!cam.unproject(uv_km1, &z)) return false;
  return cam.project(R_ck_ckm1 * z, uv_k);
}

}  // namespace gvio
