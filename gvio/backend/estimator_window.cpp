// Estimator: keyframe policy, landmark creation and budget, window maintenance (drop /
// marginalize / re-integrate) and the marginalization self-check.
#include <algorithm>
#include <cmath>
#include <queue>

#include "gvio/backend/estimator.hpp"
#include "gvio/backend/estimator_internal.hpp"
#include "gvio/backend/initializer.hpp"
#include "gvio/backend/manifold.hpp"

namespace gvio {

bool Estimator::isKeyframe(const FrameState& f) const {
  const FrameState* kf = nullptr;
  for (auto it = window_.rbegin(); it != window_.rend(); ++it)
    if ((*it)->keyframe && it->get() != &f) {
      kf = it->get();
      break;
    }
  if (!kf) return true;
  if (nsToSec(f.t - kf->t) > cfg_.kf_max_interval_s) return true;
  // Rotation-compensated parallax: rotate the keyframe's bearing into the current camera.
  const SE3& T_b_c0 = rig_.stereo.T_b_c(0);
  const Mat3 R_c_ckf = (poseFromParams(f.pose.data()) * T_b_c0).rotation().transpose() *
                       (poseFromParams(kf->pose.data()) * T_b_c0).rotation();
  const CameraModel& cam = rig_.stereo.camera(0);
  double parallax = 0.0;
  int tracked = 0, parallax_n = 0, landmarks_seen = 0;
  for (const auto& [id, o] : f.obs) {
    auto lm = landmarks_.find(id);
    if (lm != landmarks_.end() && lm->second.host->t < f.t) ++landmarks_seen;
    auto it = kf->obs.find(id);
    if (it == kf->obs.end()) continue;
    ++tracked;
    Vec3 b;
    Vec2 uv;
    if (cam.unproject(it->second.uv_left, &b) && cam.project(R_c_ckf * b, &uv)) {
      parallax += (uv - o.uv_left).norm();
      ++parallax_n;
    }
  }
  if (landmarks_seen < cfg_.kf_min_tracked_landmarks) return true;
  if (!kf->obs.empty() && tracked < cfg_.kf_min_tracked_ratio * kf->obs.size()) return true;
  return parallax_n > 0 && parallax / parallax_n > cfg_.kf_min_parallax_px;
}

void Estimator::createLandmarks(FrameState* f) {
  // Landmark budget: count the live landmarks this keyframe observes per grid cell, then add
  // new ones emptiest cell first (longest-tracked, then most certain stereo match first within
  // a cell) until the frame observes lm_max_per_frame landmarks.
  const CameraModel& cam = rig_.stereo.camera(0);
  const int cell = std::max(8, cfg_.lm_grid_px);
  const int cols = std::max(1, (cam.width() + cell - 1) / cell);
  const int rows = std::max(1, (cam.height() + cell - 1) / cell);
  auto cellOf = [&](const Vec2& uv) {
    const int cx = std::clamp(static_cast<int>(uv.x() / cell), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(uv.y() / cell), 0, rows - 1);
    return cy * cols + cx;
  };
  std::vector<int> occupancy(cols * rows, 0);
  std::vector<std::vector<const FeatureObservation*>> cand(cols * rows);
  int observed = 0;
  for (const auto& [id, o] : f->obs) {
    if (landmarks_.count(id)) {
      ++occupancy[cellOf(o.uv_left)];
      ++observed;
    } else if (o.has_right) {
      cand[cellOf(o.uv_left)].push_back(&o);
    }
  }
  int budget = cfg_.lm_max_new_per_keyframe;
  if (cfg_.lm_max_per_frame > 0) budget = std::min(budget, cfg_.lm_max_per_frame - observed);
  if (budget <= 0) return;
  for (auto& c : cand)
    std::sort(c.begin(), c.end(), [](const FeatureObservation* a, const FeatureObservation* b) {
      if (a->track_length != b->track_length) return a->track_length > b->track_length;
      const double ta = a->cov_right.trace(), tb = b->cov_right.trace();
      if (ta != tb) return ta < tb;
      return a->id < b->id;  // deterministic
    });
  // Min-heap of (occupancy, cell) over cells that still have candidates.
  using Entry = std::pair<int, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  std::vector<size_t> next(cand.size(), 0);
  for (size_t c = 0; c < cand.size(); ++c)
    if (!cand[c].empty()) heap.push({occupancy[c], static_cast<int>(c)});
  int created = 0;
  while (created < budget && !heap.empty()) {
    const int c = heap.top().second;
    heap.pop();
    bool made = false;
    while (!made && next[c] < cand[c].size()) {
      const FeatureObservation& o = *cand[c][next[c]++];
      Landmark lm;
      double depth = 0.0;
      if (!triangulateObservation(rig_.stereo, o, &lm.bearing, &depth,
                                  cfg_.lm_max_stereo_error_px))
        continue;
      if (depth < cfg_.lm_min_depth || depth > cfg_.lm_max_depth) continue;
      lm.id = o.id;
      lm.host = f;
      lm.inv_depth = 1.0 / depth;
      landmarks_[o.id] = lm;
      made = true;
    }
    if (!made) continue;  // cell exhausted
    ++created;
    if (next[c] < cand[c].size()) heap.push({++occupancy[c], c});
  }
}

void Estimator::reintegrateIfNeeded() {
  for (size_t k = 1; k < window_.size(); ++k) {
    const FrameState& a = *window_[k - 1];
    auto& p = window_[k]->imu_from_prev;
    const Vec3 bg(a.sb[3], a.sb[4], a.sb[5]);
    const Vec3 ba(a.sb[6], a.sb[7], a.sb[8]);
    if ((bg - p->biasG()).norm() > cfg_.reintegrate_bg_threshold ||
        (ba - p->biasA()).norm() > cfg_.reintegrate_ba_threshold) {
      auto q = std::make_shared<ImuPreintegrator>(*p);
      q->reintegrate(bg, ba);
      p = q;
      ++stats_.reintegrations;
    }
  }
}

void Estimator::maintainWindow() {
  const size_t n = window_.size();
  const size_t recent = static_cast<size_t>(cfg_.num_recent);
  if (n > recent) {
    const size_t idx = n - recent - 1;
    if (!window_[idx]->keyframe && idx > 0) dropFrame(idx);
  }
  int old_keyframes = 0;
  const size_t n2 = window_.size();
  for (size_t k = 0; k + recent < n2; ++k) old_keyframes += window_[k]->keyframe ? 1 : 0;
  if (old_keyframes > cfg_.max_keyframes) marginalizeOldest();
}

void Estimator::dropFrame(size_t index) {
  FrameState* f = window_[index].get();
  FrameState* next = window_[index + 1].get();
  // Concatenate the two IMU intervals (re-integrated at the first one's bias).
  auto merged = std::make_shared<ImuPreintegrator>(*f->imu_from_prev);
  merged->append(*next->imu_from_prev);
  next->imu_from_prev = merged;
  next->is_static = f->is_static && next->is_static;  // still over both intervals
  for (auto it = landmarks_.begin(); it != landmarks_.end();) {
    if (it->second.host == f) {
      it = landmarks_.erase(it);
      ++stats_.landmarks_dropped;
    } else {
      ++it;
    }
  }
  window_.erase(window_.begin() + static_cast<long>(index));
  ++stats_.frames_dropped;
}

// Diagnostic: at a converged optimum, marginalization must not move the remaining states
// (the prior's gradient replaces exactly the removed factors' gradient). Re-solves before and
// after; records the largest pose shift in stats_.marg_max_shift.
void Estimator::checkMarginalization() {
  const SolveLimits tight{50, 10.0, true};
  solve(tight);
  std::unordered_map<const FrameState*, std::array<double, 7>> before;
  for (const auto& w : window_) before[w.get()] = w->pose;
  const long marg_before = stats_.marginalizations;
  maintainWindow();
  if (stats_.marginalizations > marg_before) {
    solve(tight);
    for (const auto& w : window_)
      stats_.marg_max_shift = std::max(stats_.marg_max_shift,
                                       poseMinus(w->pose.data(), before.at(w.get()).data()).norm());
  }
}

}  // namespace gvio
