// Estimator: frame intake, IMU buffering and prediction, state access, status and statistics.
#include "gvio/backend/estimator.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <queue>

#include "gvio/backend/estimator_internal.hpp"
#include "gvio/backend/initializer.hpp"
#include "gvio/backend/manifold.hpp"
#include "gvio/backend/window_solver.hpp"

namespace gvio {

const char* toString(EstimatorStatus s) {
  switch (s) {
    case EstimatorStatus::kUninitialized:
      return "uninitialized";
    case EstimatorStatus::kTracking:
      return "tracking";
    case EstimatorStatus::kLost:
      return "lost";
    case EstimatorStatus::kDiverged:
      return "diverged";
  }
  return "?";
}

ceres::CostFunction* Estimator::Prior::makeCost() const {
  std::vector<int> sizes;
  for (const auto& b : blocks) sizes.push_back(b.size());
  return new LinearPriorFactor(sizes, x_bar, r, J);
}

std::vector<double*> Estimator::Prior::params() const {
  std::vector<double*> p;
  for (const auto& b : blocks) p.push_back(b.ptr());
  return p;
}

Estimator::Estimator(const RigCalibration& rig, const BackendConfig& cfg)
    : rig_(rig), imu_calib_(rig.imu), cfg_(cfg), g_w_(0.0, 0.0, -cfg.gravity) {
  if (!rig_.stereo.valid()) throw std::invalid_argument("Estimator: stereo calibration missing");
  if (cfg_.max_keyframes < 2 || cfg_.num_recent < 1)
    throw std::invalid_argument(
        "Estimator: backend.window.max_keyframes must be >= 2 and "
        "backend.window.num_recent >= 1");
  imu_calib_.gyro_noise_density *= cfg_.imu_noise_scale;
  imu_calib_.accel_noise_density *= cfg_.imu_noise_scale;
  imu_calib_.gyro_random_walk *= cfg_.imu_noise_scale * cfg_.bias_walk_scale;
  imu_calib_.accel_random_walk *= cfg_.imu_noise_scale * cfg_.bias_walk_scale;
  td_.x = cfg_.time_offset_initial_s;
  pose_manifold_ = std::make_unique<PoseManifold>();
  loss_ = std::make_unique<ceres::CauchyLoss>(cfg_.cauchy_scale);
}

Estimator::~Estimator() = default;

void Estimator::reset() {
  imu_.clear();
  init_frames_.clear();
  given_init_.reset();
  initialized_ = false;
  status_ = EstimatorStatus::kUninitialized;
  lost_count_ = 0;
  first_data_t_ = -1;
  landmarks_.clear();
  window_.clear();
  prior_.reset();
  // The offset estimates are kept (a property of the rig); their priors restart.
  td_.has_fej = dtr_.has_fej = false;
  const long frames = stats_.frames;
  stats_ = BackendStats{};
  stats_.frames = frames;
}

void Estimator::initializeWith(const State& s) {
  given_init_ = s;
  propagate_given_ = false;
}

bool Estimator::restartFromLatest() {
  const State s = latestState();
  if (!s.valid || !s.T_w_b.translation().allFinite() || !s.v_w.allFinite()) return false;
  auto first = std::upper_bound(imu_.begin(), imu_.end(), s.t,
                                [](TimeNs t, const ImuSample& m) { return t < m.t; });
  if (first != imu_.begin()) --first;  // from the last sample at or before s.t
  std::vector<ImuSample> imu(first, imu_.end());
  reset();
  imu_ = std::move(imu);
  given_init_ = s;
  propagate_given_ = true;
  return true;
}

State Estimator::predict(const State& from, const ImuPreintegrator& preint) const {
  State to = from;
  const Mat3 R_i = from.T_w_b.rotation();
  const double dt = preint.dt();
  to.T_w_b = SE3(Mat3(R_i * preint.dR()), from.T_w_b.translation() + from.v_w * dt +
                                              0.5 * g_w_ * dt * dt + R_i * preint.dp());
  to.v_w = from.v_w + g_w_ * dt + R_i * preint.dv();
  return to;
}

void Estimator::addImu(const ImuSample& s) {
  if (!s.gyro.allFinite() || !s.accel.allFinite()) return;  // unsafe to integrate: skip
  if (!imu_.empty() && s.t <= imu_.back().t) return;        // non-monotonic: skip
  if (first_data_t_ < 0) first_data_t_ = s.t;
  imu_.push_back(s);
}

std::shared_ptr<ImuPreintegrator> Estimator::preintegrate(TimeNs t0, TimeNs t1, const Vec3& bg,
                                                          const Vec3& ba) const {
  std::vector<ImuSample> samples;
  if (!imu_.empty() && imu_.back().t < t1 && nsToSec(t1 - imu_.back().t) <= cfg_.max_imu_gap_s) {
    // The frame is slightly newer than the last sample: hold the last sample.
    std::vector<ImuSample> buf(imu_.begin(), imu_.end());
    ImuSample hold = buf.back();
    hold.t = t1;
    buf.push_back(hold);
    samples = imuSamplesBetween(buf, t0, t1);
  } else {
    samples = imuSamplesBetween(imu_, t0, t1);
  }
  if (samples.size() < 2) return nullptr;
  auto p = std::make_shared<ImuPreintegrator>(imu_calib_, bg, ba);
  for (const auto& s : samples) p->add(s);
  return p;
}

State Estimator::toState(const FrameState& f) const {
  State s;
  s.t = f.t;
  s.T_w_b = poseFromParams(f.pose.data());
  s.v_w = Vec3(f.sb[0], f.sb[1], f.sb[2]);
  s.b_g = Vec3(f.sb[3], f.sb[4], f.sb[5]);
  s.b_a = Vec3(f.sb[6], f.sb[7], f.sb[8]);
  s.valid = initialized_ && status_ != EstimatorStatus::kDiverged;
  return s;
}

std::vector<State> Estimator::windowStates() const {
  std::vector<State> out;
  for (const auto& f : window_) out.push_back(toState(*f));
  return out;
}

State Estimator::latestState() const {
  if (window_.empty()) return State{};
  return toState(*window_.back());
}

std::vector<std::pair<int64_t, Vec3>> Estimator::landmarkPositions(int min_frames) const {
  std::vector<std::pair<int64_t, Vec3>> out;
  out.reserve(landmarks_.size());
  const SE3& T_b_c0 = rig_.stereo.T_b_c(0);
  for (const auto& [id, lm] : landmarks_) {
    if (!lm.host || !(lm.inv_depth > 0.0) || !std::isfinite(lm.inv_depth)) continue;
    int seen = 0;
    for (const auto& f : window_) seen += f->obs.count(id) ? 1 : 0;
    if (seen < min_frames) continue;
    const SE3 T_w_c = poseFromParams(lm.host->pose.data()) * T_b_c0;
    out.emplace_back(id, T_w_c * (lm.bearing / lm.inv_depth));
  }
  return out;
}

State Estimator::addFrame(const FrameObservations& obs) {
  ++stats_.frames;
  if (first_data_t_ < 0) first_data_t_ = obs.t;
  State invalid;
  invalid.t = obs.t;
  if (!window_.empty() && obs.t <= window_.back()->t) return invalid;  // non-monotonic
  if (!initialized_) {
    if (given_init_) {
      State s = *given_init_;
      stats_.init_method = "given";
      if (propagate_given_) {
        auto preint = obs.t > s.t ? preintegrate(s.t, obs.t, s.b_g, s.b_a) : nullptr;
        if (!preint) {  // the IMU does not reach this frame yet: wait for a later one
          pruneImu();
          return invalid;
        }
        s = predict(s, *preint);
        stats_.init_method = "continued";
      }
      s.t = obs.t;
      given_init_.reset();
      propagate_given_ = false;
      startWindow(obs, s);
    } else if (!tryInitialize(obs)) {
      pruneImu();
      return invalid;
    }
    stats_.init_time = obs.t;
    stats_.init_data_s = nsToSec(obs.t - first_data_t_);
    updateStats();
    pruneImu();
    return latestState();
  }
  if (status_ == EstimatorStatus::kDiverged) return invalid;

  const FrameState& last = *window_.back();
  const Vec3 bg(last.sb[3], last.sb[4], last.sb[5]);
  const Vec3 ba(last.sb[6], last.sb[7], last.sb[8]);
  auto preint = preintegrate(last.t, obs.t, bg, ba);
  if (!preint) return invalid;  // IMU does not cover the interval: skip the frame

  // IMU prediction (Forster eq. 33).
  auto f = std::make_unique<FrameState>();
  f->t = obs.t;
  f->frame_index = obs.frame_index;
  f->imu_from_prev = preint;
  const State pred = predict(toState(last), *preint);
  poseToParams(pred.T_w_b, f->pose.data());
  for (int i = 0; i < 3; ++i) f->sb[i] = pred.v_w[i];
  for (int i = 3; i < 9; ++i) f->sb[i] = last.sb[i];
  addObservations(f.get(), obs);
  window_.push_back(std::move(f));
  FrameState* cur = window_.back().get();
  cur->keyframe = isKeyframe(*cur);
  cur->is_static = detectStatic(*cur);
  if (cur->keyframe) createLandmarks(cur);

  solve();
  rejectOutliers();
  reintegrateIfNeeded();
  recordStatic(*cur);
  updateStatus(*cur);
  const State out = toState(*cur);
  if (cfg_.debug_check_marginalization) {
    checkMarginalization();
  } else {
    maintainWindow();
  }
  updateStats();
  pruneImu();
  return out;
}

void Estimator::addObservations(FrameState* f, const FrameObservations& obs) {
  // Image velocities: the backward difference to the previous frame (the newest in the
  // window), and for that frame's observation the forward difference to this one
  // (imageVelocity() blends them).
  FrameState* prev = window_.empty() ? nullptr : window_.back().get();
  const double dt = prev ? nsToSec(obs.t - prev->t) : 0.0;
  if (dt > 0.0) frame_dt_ = 0.9 * frame_dt_ + 0.1 * dt;  // smoothed frame interval
  for (const auto& o : obs.features) {
    if (o.id < 0 || !o.uv_left.allFinite() || !o.cov_left.allFinite()) continue;
    FeatureObservation c = o;
    if (c.has_right && (!c.uv_right.allFinite() || !c.cov_right.allFinite())) c.has_right = false;
    c.has_velocity = c.has_forward = false;
    if (prev && dt > 0.0) {
      auto it = prev->obs.find(o.id);
      if (it != prev->obs.end()) {
        FeatureObservation& p = it->second;
        c.has_velocity = true;
        c.vel_left = (c.uv_left - p.uv_left) / dt;
        c.vel_right =
            c.has_right && p.has_right ? Vec2((c.uv_right - p.uv_right) / dt) : c.vel_left;
        p.has_forward = true;
        p.fwd_left = c.vel_left;
        p.fwd_right = c.vel_right;
      }
    }
    f->obs[o.id] = c;
  }
}

void Estimator::updateStatus(const FrameState& latest) {
  bool finite = true;
  for (const auto& f : window_) {
    for (double v : f->pose) finite = finite && std::isfinite(v);
    for (double v : f->sb) finite = finite && std::isfinite(v);
  }
  const Eigen::Map<const Vec9> sb(latest.sb.data());
  if (!finite || sb.head<3>().norm() > cfg_.max_velocity ||
      sb.segment<3>(3).norm() > cfg_.max_bias_g || sb.tail<3>().norm() > cfg_.max_bias_a) {
    status_ = EstimatorStatus::kDiverged;
    return;
  }
  int seen = 0;
  for (const auto& [id, o] : latest.obs) {
    auto it = landmarks_.find(id);
    if (it != landmarks_.end()) ++seen;
  }
  lost_count_ = seen < cfg_.lost_min_landmarks ? lost_count_ + 1 : 0;
  status_ = lost_count_ >= cfg_.lost_frames ? EstimatorStatus::kLost : EstimatorStatus::kTracking;
}

void Estimator::updateStats() {
  stats_.num_states = static_cast<int>(window_.size());
  stats_.num_keyframes = 0;
  for (const auto& f : window_) stats_.num_keyframes += f->keyframe ? 1 : 0;
  stats_.num_landmarks = static_cast<int>(landmarks_.size());
  stats_.num_imu_factors = window_.empty() ? 0 : static_cast<int>(window_.size()) - 1;
  int vis = 0;
  for (const auto& [id, lm] : landmarks_) vis += static_cast<int>(visualTerms(lm).size());
  stats_.num_visual_factors = vis;
}

void Estimator::pruneImu() {
  TimeNs keep_from;
  if (given_init_ && propagate_given_) {
    keep_from = given_init_->t;  // restartFromLatest: propagated from there
  } else if (initialized_ && !window_.empty()) {
    keep_from = window_.back()->t - secToNs(std::max(0.05, cfg_.zupt_window_s + 0.05));
  } else {
    const TimeNs oldest =
        init_frames_.empty() ? (imu_.empty() ? 0 : imu_.back().t) : init_frames_.front().t;
    keep_from = oldest - secToNs(cfg_.init_standstill_window_s + 0.1);
  }
  auto it = std::lower_bound(imu_.begin(), imu_.end(), keep_from,
                             [](const ImuSample& s, TimeNs t) { return s.t < t; });
  if (it != imu_.begin()) imu_.erase(imu_.begin(), it - 1);
}

}  // namespace gvio
