#include "gvio/frontend/frontend.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "gvio/frontend/dense_sampling.hpp"

namespace gvio {
namespace {

cv::Point2f toCv(const Vec2& v) {
  return cv::Point2f(static_cast<float>(v.x()), static_cast<float>(v.y()));
}
Vec2 toVec(const cv::Point2f& p) { return Vec2(p.x, p.y); }

bool needsUncertaintyGate(const VerifierConfig& v) { return v.mode != "none"; }

}  // namespace

FrontendStats& FrontendStats::operator+=(const FrontendStats& o) {
  frames += o.frames;
  tracked_left += o.tracked_left;
  lost_left += o.lost_left;
  pruned += o.pruned;
  tracked_right += o.tracked_right;
  lost_right += o.lost_right;
  rejected_temporal_right += o.rejected_temporal_right;
  new_features += o.new_features;
  stereo += o.stereo;
  features += o.features;
  with_right += o.with_right;
  detect_ms += o.detect_ms;
  temporal_ms += o.temporal_ms;
  stereo_ms += o.stereo_ms;
  verify_ms += o.verify_ms;
  total_ms += o.total_ms;
  return *this;
}

Frontend::Frontend(const FrontendConfig& cfg, const StereoCalibration& calib,
                   std::unique_ptr<StereoMatcher> matcher,
                   std::unique_ptr<DenseFlow> temporal_flow)
    : cfg_(cfg),
      calib_(calib),
      detector_(cfg.detector),
      matcher_(matcher ? std::move(matcher) : makeStereoMatcher(cfg.stereo.matcher, cfg, calib)),
      verifier_(cfg.verifier, calib) {
  R_c1_c0_ = calib_.T_c1_c0().rotation();
  if (cfg_.klt.gain_compensation && cfg_.klt.impl != "gvio")
    throw std::invalid_argument(
        "frontend.klt.gain_compensation=true needs frontend.klt.impl=gvio (OpenCV's kernel has none)");
  const std::string& tt = cfg_.temporal.tracker;
  if (tt == "dense") {
    temporal_flow_ = temporal_flow ? std::move(temporal_flow) : std::make_unique<DisFlow>(cfg_.dense);
  } else if (tt == "searaft") {
    if (!temporal_flow)
      throw std::runtime_error(
          "frontend.temporal.tracker=searaft: the SEA-RAFT flow is not available (gvio/learned "
          "not built with LibTorch, or no weights); use klt or dense");
    temporal_flow_ = std::move(temporal_flow);
  } else if (tt != "klt") {
    throw std::invalid_argument("frontend.temporal.tracker: unknown tracker '" + tt +
                                "' (expected klt, dense or searaft)");
  }
}

void Frontend::checkImages(const StereoFrame& f) const {
  for (int i = 0; i < 2; ++i) {
    const cv::Mat& im = i == 0 ? f.left : f.right;
    const std::string which = i == 0 ? "left" : "right";
    if (im.empty() || im.type() != CV_8UC1)
      throw std::invalid_argument("Frontend: frame " + std::to_string(f.index) + " " + which +
                                  " image is empty or not 8-bit grayscale");
    const CameraModel& cam = calib_.camera(i);
    if (im.cols != cam.width() || im.rows != cam.height())
      throw std::invalid_argument(
          "Frontend: frame " + std::to_string(f.index) + " " + which + " image is " +
          std::to_string(im.cols) + "x" + std::to_string(im.rows) + ", calibration says " +
          std::to_string(cam.width()) + "x" + std::to_string(cam.height()));
  }
}

Mat2 Frontend::covariance(double uncertainty) const {
  // Eq. 8: Sigma_pro = Sigma_obs + lambda sigma_hat^2 I; KLT observations keep Sigma_obs.
  Mat2 c = cfg_.covariance.sigma_obs_px2 * Mat2::Identity();
  if (cfg_.covariance.weighting && uncertainty >= 0.0)
    c += cfg_.covariance.lambda_px2 * uncertainty * uncertainty * Mat2::Identity();
  return c;
}

FrameObservations Frontend::process(const StereoFrame& frame, const std::optional<Mat3>& R) {
  checkImages(frame);
  ScopedTimer total(&timers_, "frontend.total");
  FrontendStats st;
  st.frames = 1;
  debug_ = FrameDebug();
  {
    ScopedTimer t(&timers_, "frontend.pyramid");
    // Enough levels for the temporal tracker and for a KLT stereo matcher (the levels above
    // cfg.klt.pyr_levels are tiny, and unused by the temporal tracker).
    const bool klt_stereo = matcher_->name() == "klt";
    const int levels =
        std::max(cfg_.klt.pyr_levels, klt_stereo ? cfg_.stereo.klt_pyr_levels : 0);
    // The pyramid's border must cover the largest window that tracks in it (else OpenCV
    // rebuilds the pyramid inside every call).
    const int win = std::max({cfg_.klt.win_px, cfg_.klt.retry_win_px,
                              klt_stereo ? cfg_.stereo.klt_win_px : 0});
    pyr_l_ = buildPyramid(frame.left, cfg_.klt, levels, win);
    pyr_r_ = buildPyramid(frame.right, cfg_.klt, levels, win);
    // Pyramids count toward the temporal stage (they serve it first) in the per-frame stats.
    st.temporal_ms += t.stop();
  }
  if (have_prev_) trackTemporal(frame, R, &st);
  if (cfg_.detector.prune_tracked) pruneTracked(&st);
  {
    ScopedTimer t(&timers_, "frontend.verify_temporal");
    if (cfg_.verifier.verify_temporal_right) verifyTemporalRight(&st);
    st.verify_ms += t.stop();
  }
  detectNew(frame, &st);
  matchStereo(frame, &st);
  FrameObservations out = output(frame, &st);

  prev_left_ = frame.left;
  prev_right_ = frame.right;
  std::swap(prev_pyr_l_, pyr_l_);
  std::swap(prev_pyr_r_, pyr_r_);
  have_prev_ = true;
  ++frames_;
  st.total_ms = total.stop();
  last_ = st;
  total_ += st;
  return out;
}

void Frontend::trackTemporal(const StereoFrame& frame, const std::optional<Mat3>& R,
                             FrontendStats* st) {
  ScopedTimer t(&timers_, "frontend.temporal");
  for (Track& tr : tracks_) tr.prev_uv_l = tr.uv_l;
  if (temporal_flow_) {
    trackTemporalDense(frame, st);
  } else {
    trackTemporalKlt(R, st);
  }
  st->temporal_ms += t.stop();
}

void Frontend::trackTemporalKlt(const std::optional<Mat3>& R, FrontendStats* st) {
  const bool prior = R.has_value() && cfg_.temporal.use_rotation_prior;
  // Right-camera rotation k-1 -> k: R_c1 = R_c1_c0 R_c0 R_c0_c1 (rigid rig).
  const Mat3 R_right = prior ? Mat3(R_c1_c0_ * (*R) * R_c1_c0_.transpose()) : Mat3::Identity();
  // Left stream: every track; right stream: tracks with a right observation (independently).
  std::vector<cv::Point2f> pl, il, pr, ir;
  std::vector<size_t> right_idx;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const Track& tr = tracks_[i];
    pl.push_back(toCv(tr.uv_l));
    Vec2 g = tr.uv_l;
    if (prior && !(predictRotated(calib_.camera(0), *R, tr.uv_l, &g) &&
                   calib_.camera(0).inImage(g)))
      g = tr.uv_l;
    il.push_back(toCv(g));
    if (!tr.has_right) continue;
    right_idx.push_back(i);
    pr.push_back(toCv(tr.uv_r));
    g = tr.uv_r;
    if (prior && !(predictRotated(calib_.camera(1), R_right, tr.uv_r, &g) &&
                   calib_.camera(1).inImage(g)))
      g = tr.uv_r;
    ir.push_back(toCv(g));
  }
  const KltResult rl = trackKlt(prev_pyr_l_, pyr_l_, pl, &il, cfg_.klt);
  const KltResult rr = trackKlt(prev_pyr_r_, pyr_r_, pr, &ir, cfg_.klt);
  for (size_t k = 0; k < right_idx.size(); ++k) {
    Track& tr = tracks_[right_idx[k]];
    if (rr.ok[k]) {
      tr.uv_r = toVec(rr.pts[k]);
      tr.cov_r = covariance(-1.0);  // eq. 1: KLT observations carry Sigma_obs
      tr.source = StereoSource::kTemporal;
      tr.uncertainty = -1.0;
    } else {
      tr.has_right = false;
      tr.source = StereoSource::kNone;
      if (rl.ok[right_idx[k]]) ++st->lost_right;  // counted only where the feature survives
    }
  }
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (!rl.ok[i]) {
      ++st->lost_left;
      continue;
    }
    Track tr = tracks_[i];
    tr.uv_l = toVec(rl.pts[i]);
    tr.cov_l = covariance(-1.0);
    ++tr.length;
    if (tr.has_right) ++st->tracked_right;
    kept.push_back(tr);
  }
  st->tracked_left = static_cast<int>(kept.size());
  tracks_.swap(kept);
}

void Frontend::trackTemporalDense(const StereoFrame& frame, FrontendStats* st) {
  // Ablation "temporal: dense": DIS flow k-1 -> k on both streams, sampled at the features
  // (eq. 4), gated by the normalized consistency error like a dense stereo match.
  cv::Mat fl, sl, fr, sr;
  temporal_flow_->computeWithUncertainty(prev_left_, frame.left, &fl, &sl);
  temporal_flow_->computeWithUncertainty(prev_right_, frame.right, &fr, &sr);
  const bool gate = needsUncertaintyGate(cfg_.verifier);
  std::vector<Track> kept;
  for (Track tr : tracks_) {
    double f[2], s = 0.0;
    Vec2 uv = tr.uv_l;
    bool ok = sampleBilinear(fl, tr.uv_l, f) && sampleBilinear(sl, tr.uv_l, &s);
    if (ok) uv += Vec2(f[0], f[1]);
    ok = ok && calib_.camera(0).inImage(uv, 1.0) && !(gate && s >= cfg_.verifier.eps_net);
    if (!ok) {
      ++st->lost_left;
      continue;
    }
    tr.uv_l = uv;
    tr.cov_l = covariance(s);
    ++tr.length;
    if (tr.has_right) {
      Vec2 uvr = tr.uv_r;
      double sr_val = 0.0;
      bool okr = sampleBilinear(fr, tr.uv_r, f) && sampleBilinear(sr, tr.uv_r, &sr_val);
      if (okr) uvr += Vec2(f[0], f[1]);
      okr = okr && calib_.camera(1).inImage(uvr, 1.0) && !(gate && sr_val >= cfg_.verifier.eps_net);
      if (okr) {
        tr.uv_r = uvr;
        tr.cov_r = covariance(sr_val);
        tr.source = StereoSource::kTemporal;
        tr.uncertainty = -1.0;
        ++st->tracked_right;
      } else {
        tr.has_right = false;
        tr.source = StereoSource::kNone;
        ++st->lost_right;
      }
    }
    kept.push_back(tr);
  }
  st->tracked_left = static_cast<int>(kept.size());
  tracks_.swap(kept);
}

void Frontend::pruneTracked(FrontendStats* st) {
  ScopedTimer t(&timers_, "frontend.prune");
  std::vector<cv::Point2f> pts;
  std::vector<int> prio;
  for (const Track& tr : tracks_) {
    pts.push_back(toCv(tr.uv_l));
    prio.push_back(tr.length);
  }
  const std::vector<uint8_t> keep = keepByGrid(pts, prio, pyr_l_[0].size(), cfg_.detector,
                 cfg_.detector.max_per_cell + cfg_.detector.prune_cell_slack);
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (keep[i]) kept.push_back(tracks_[i]);
  }
  st->pruned = static_cast<int>(tracks_.size() - kept.size());
  st->tracked_left -= st->pruned;
  tracks_.swap(kept);
  st->detect_ms += t.stop();  // density control belongs to the detection budget
}

void Frontend::verifyTemporalRight(FrontendStats* st) {
  for (Track& tr : tracks_) {
    if (!tr.has_right || tr.source != StereoSource::kTemporal) continue;
    StereoAttempt a;
    a.id = tr.id;
    a.uv_left = tr.uv_l;
    a.uv_right = tr.uv_r;
    a.temporal = true;
    a.verdict = verifier_.verifyGeometry(tr.uv_l, tr.uv_r, &a.residual);
    if (a.verdict != MatchVerdict::kAccepted) {
      tr.has_right = false;
      tr.source = StereoSource::kNone;
      ++st->rejected_temporal_right;
    }
    debug_.stereo.push_back(a);
  }
}

void Frontend::detectNew(const StereoFrame& frame, FrontendStats* st) {
  ScopedTimer t(&timers_, "frontend.detect");
  std::vector<cv::Point2f> existing;
  existing.reserve(tracks_.size());
  for (const Track& tr : tracks_) existing.push_back(toCv(tr.uv_l));
  const std::vector<cv::Point2f> fresh = detector_.detect(frame.left, existing);
  for (const cv::Point2f& p : fresh) {
    Track tr;
    tr.id = next_id_++;
    tr.uv_l = toVec(p);
    tr.cov_l = covariance(-1.0);  // eq. 2: new FAST features carry Sigma_obs
    tracks_.push_back(tr);
  }
  st->new_features = static_cast<int>(fresh.size());
  st->detect_ms += t.stop();
}

void Frontend::matchStereo(const StereoFrame& frame, FrontendStats* st) {
  std::vector<size_t> idx;
  std::vector<Vec2> uv;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const Track& tr = tracks_[i];
    const bool fresh = tr.length == 1;
    const bool retry =
        cfg_.stereo.rematch_lost_right && tr.stereo_fails < cfg_.stereo.max_rematch_tries;
    if (tr.has_right || !(fresh || retry)) continue;
    idx.push_back(i);
    uv.push_back(tr.uv_l);
  }
  if (idx.empty()) return;
  StereoMatches m;
  {
    ScopedTimer t(&timers_, "frontend.stereo");
    StereoImages im{frame.left, frame.right, &pyr_l_, &pyr_r_};
    m = matcher_->match(im, uv);
    st->stereo_ms += t.stop();
  }
  if (m.uv_right.size() != idx.size() || m.valid.size() != idx.size() ||
      (!m.uncertainty.empty() && m.uncertainty.size() != idx.size()))
    throw std::logic_error("stereo matcher '" + matcher_->name() + "' returned wrong sizes");
  ScopedTimer t(&timers_, "frontend.verify");
  for (size_t k = 0; k < idx.size(); ++k) {
    Track& tr = tracks_[idx[k]];
    StereoAttempt a;
    a.id = tr.id;
    a.uv_left = tr.uv_l;
    a.uv_right = m.uv_right[k];
    a.uncertainty = m.uncertainty.empty() ? -1.0 : m.uncertainty[k];
    a.verdict = m.valid[k] ? verifier_.verify(tr.uv_l, a.uv_right, a.uncertainty, &a.residual)
                           : MatchVerdict::kInvalid;
    st->stereo.add(a.verdict);
    if (a.verdict != MatchVerdict::kAccepted) {
      ++tr.stereo_fails;
    } else {
      tr.stereo_fails = 0;
      tr.has_right = true;
      tr.uv_r = a.uv_right;
      tr.source = matcher_->source();
      tr.uncertainty = a.uncertainty;
      // KLT stereo has no sigma_hat: Sigma_obs; dense/learned: Sigma_pro (eq. 8).
      tr.cov_r = covariance(a.uncertainty);
    }
    debug_.stereo.push_back(a);
  }
  st->verify_ms += t.stop();
}

FrameObservations Frontend::output(const StereoFrame& frame, FrontendStats* st) {
  FrameObservations out;
  out.t = frame.t;
  out.frame_index = frame.index;
  out.features.reserve(tracks_.size());
  for (const Track& tr : tracks_) {
    FeatureObservation o;
    o.id = tr.id;
    o.track_length = tr.length;
    o.uv_left = tr.uv_l;
    o.cov_left = tr.cov_l;
    o.has_right = tr.has_right;
    if (tr.has_right) {
      o.uv_right = tr.uv_r;
      o.cov_right = tr.cov_r;
      o.right_source = tr.source;
      o.uncertainty = tr.uncertainty;
      ++st->with_right;
    }
    out.features.push_back(o);
    debug_.prev_uv_left.push_back(tr.length > 1 ? tr.prev_uv_l
                                                : Vec2::Constant(std::nan("")));
  }
  st->features = static_cast<int>(out.features.size());
  return out;
}

}  // namespace gvio
