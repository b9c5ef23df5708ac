#include "gvio/backend/estimator.hpp"

#include "gvio/backend/window_solver.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <queue>

#include "gvio/backend/estimator_internal.hpp"
#include "gvio/backend/initializer.hpp"
#include "gvio/backend/manifold.hpp"

namespace gvio {

const char* toString(EstimatorStatus s) {
  switch (s) {
    case EstimatorStatus::kUninitialized: return "uninitialized";
    case EstimatorStatus::kTracking: return "tracking";
    case EstimatorStatus::kLost: return "lost";
    case EstimatorStatus::kDiverged: return "diverged";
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
    throw std::invalid_argument("Estimator: backend.window.max_keyframes must be >= 2 and "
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
  if (!imu_.empty() && s.t <= imu_.back().t) return;          // non-monotonic: skip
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
        c.vel_right = c.has_right && p.has_right ? Vec2((c.uv_right - p.uv_right) / dt)
                                                 : c.vel_left;
        p.has_forward = true;
        p.fwd_left = c.vel_left;
        p.fwd_right = c.vel_right;
      }
    }
    f->obs[o.id] = c;
  }
}

void Estimator::startWindow(const FrameObservations& obs, const State& s) {
  auto f = std::make_unique<FrameState>();
  f->t = obs.t;
  f->frame_index = obs.frame_index;
  f->keyframe = true;
  poseToParams(s.T_w_b, f->pose.data());
  for (int i = 0; i < 3; ++i) {
    f->sb[i] = s.v_w[i];
    f->sb[3 + i] = s.b_g[i];
    f->sb[6 + i] = s.b_a[i];
  }
  addObservations(f.get(), obs);
  window_.push_back(std::move(f));
  FrameState* cur = window_.back().get();
  createLandmarks(cur);

  // Initial prior: gauge (position, yaw) and the initializer's uncertainty (roll/pitch,
  // velocity, biases). Rotation sigmas are about world axes; the tangent is the body frame,
  // so the rotation rows are diag(1/sigma) R_w_b (dtheta_w = R dphi_b).
  prior_ = std::make_unique<Prior>();
  prior_->blocks = {{cur, true}, {cur, false}};
  prior_->x_bar = {std::vector<double>(cur->pose.begin(), cur->pose.end()),
                   std::vector<double>(cur->sb.begin(), cur->sb.end())};
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(15, 15);
  J.block<3, 3>(0, 0) = Mat3::Identity() / cfg_.init_prior_sigma_p;
  const Vec3 inv_rot(1.0 / cfg_.init_prior_sigma_rp, 1.0 / cfg_.init_prior_sigma_rp,
                     1.0 / cfg_.init_prior_sigma_yaw);
  J.block<3, 3>(3, 3) = inv_rot.asDiagonal() * s.T_w_b.rotation();
  J.block<3, 3>(6, 6) = Mat3::Identity() / cfg_.init_prior_sigma_v;
  J.block<3, 3>(9, 9) = Mat3::Identity() / cfg_.init_prior_sigma_bg;
  J.block<3, 3>(12, 12) = Mat3::Identity() / cfg_.init_prior_sigma_ba;
  // The time offsets' priors: the configured mean and sigma of td (a restart keeps the
  // estimates and starts from them), zero +- its sigma for the right camera's delay.
  auto addScalarPrior = [&](ScalarState* st, double sigma) {
    prior_->blocks.push_back({nullptr, false, &st->x});
    prior_->x_bar.push_back({st->x});
    const int n = static_cast<int>(J.rows());
    J.conservativeResize(n + 1, n + 1);
    J.row(n).setZero();
    J.col(n).setZero();
    J(n, n) = 1.0 / sigma;
    st->has_fej = true;
    st->fej = st->x;
  };
  if (cfg_.time_offset_estimate) addScalarPrior(&td_, cfg_.time_offset_prior_sigma_s);
  if (estimatesRightOffset()) addScalarPrior(&dtr_, cfg_.time_offset_right_prior_sigma_s);
  prior_->J = J;
  prior_->r = Eigen::VectorXd::Zero(J.rows());
  cur->has_fej_pose = cur->has_fej_sb = true;
  cur->fej_pose = cur->pose;
  cur->fej_sb = cur->sb;
  stats_.prior_dim = static_cast<int>(J.rows());
  initialized_ = true;
  status_ = EstimatorStatus::kTracking;
  init_frames_.clear();
}

bool Estimator::tryInitialize(const FrameObservations& obs) {
  init_frames_.push_back(obs);
  while (static_cast<int>(init_frames_.size()) > std::max(2, cfg_.init_moving_frames))
    init_frames_.pop_front();
  // Standstill: IMU quiet over the window and (when available) no image motion.
  const TimeNs t_begin = obs.t - secToNs(cfg_.init_standstill_window_s);
  if (!imu_.empty() && imu_.front().t <= t_begin) {
    std::vector<ImuSample> win;
    for (const auto& s : imu_)
      if (s.t >= t_begin && s.t <= obs.t) win.push_back(s);
    const StandstillResult st = detectStandstill(win, cfg_.init_standstill_max_gyro_std,
                                                 cfg_.init_standstill_max_accel_std);
    // The median, not the mean: a moving object in front of a still camera must not turn a
    // standstill into a "moving start" aligned to the object's motion.
    const bool still_image =
        medianImageMotionPx(init_frames_.front(), obs) < cfg_.init_min_motion_px;
    if (st.ok && still_image) {
      State s;
      s.t = obs.t;
      s.T_w_b = SE3(st.R_w_b, Vec3::Zero());
      s.b_g = st.mean_gyro;
      stats_.init_method = "standstill";
      startWindow(obs, s);
      return true;
    }
  }
  // Moving start: visual-inertial alignment over the buffered frames. Without image motion
  // it is degenerate: wait for the standstill test instead.
  if (static_cast<int>(init_frames_.size()) < cfg_.init_moving_frames) return false;
  if (medianImageMotionPx(init_frames_.front(), obs) < cfg_.init_min_motion_px) return false;
  std::vector<FrameObservations> frames(init_frames_.begin(), init_frames_.end());
  std::vector<SE3> T_b0_bk;
  if (!estimateStereoPoses(rig_.stereo, frames, cfg_.init_min_features,
                           cfg_.lm_max_stereo_error_px, &T_b0_bk))
    return false;
  std::vector<ImuPreintegrator> preints;
  for (size_t k = 1; k < frames.size(); ++k) {
    auto p = preintegrate(frames[k - 1].t, frames[k].t, Vec3::Zero(), Vec3::Zero());
    if (!p) return false;
    preints.push_back(*p);
  }
  const Vec3 bg = solveGyroBias(T_b0_bk, &preints);
  const AlignmentResult al = alignVisualInertial(T_b0_bk, preints, cfg_.gravity);
  if (!al.ok || bg.norm() > cfg_.max_bias_g) return false;
  const Mat3 R_w_b0 = gravityAlignedRotation(-al.g_b0);
  State s;
  s.t = obs.t;
  s.T_w_b = SE3(Mat3(R_w_b0 * T_b0_bk.back().rotation()), R_w_b0 * T_b0_bk.back().translation());
  s.v_w = R_w_b0 * al.v_b0.back();
  s.b_g = bg;
  stats_.init_method = "moving";
  startWindow(obs, s);
  return true;
}

// Zero-velocity test over [t_ref, t_cur], t_ref the oldest window frame at most
// zupt_window_s back (right after initialization only the previous frame): quiet IMU and a
// still image (median feature displacement: moving objects on fewer than half of the tracks
// do not count).
bool Estimator::detectStatic(const FrameState& cur) const {
  const FrameState* ref = nullptr;
  for (const auto& f : window_) {
    if (f.get() == &cur) break;
    if (nsToSec(cur.t - f->t) <= cfg_.zupt_window_s + 1e-6) {
      ref = f.get();
      break;
    }
  }
  if (!ref) return false;
  int shared = 0;
  const double motion = medianImageMotionPx(ref->obs, cur.obs, &shared);
  if (shared < cfg_.zupt_min_tracks || !(motion < cfg_.zupt_max_motion_px)) return false;
  std::vector<ImuSample> win;
  for (const auto& s : imu_)
    if (s.t >= ref->t && s.t <= cur.t) win.push_back(s);
  return detectStandstill(win, cfg_.zupt_max_gyro_std, cfg_.zupt_max_accel_std).ok;
}

void Estimator::recordStatic(const FrameState& cur) {
  stats_.last_static = cur.is_static;
  if (!cur.is_static) return;
  ++stats_.static_frames;
  const double speed = Eigen::Map<const Vec3>(cur.sb.data()).norm();
  stats_.max_static_speed = std::max(stats_.max_static_speed, speed);
  if (!(speed <= cfg_.zupt_max_static_speed)) ++stats_.static_speed_violations;
}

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
      if (!triangulateStereo(rig_.stereo, o, &lm.bearing, &depth, cfg_.lm_max_stereo_error_px))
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

std::vector<VisualTerm> Estimator::visualTerms(const Landmark& lm) const {
  std::vector<VisualTerm> out;
  auto h = lm.host->obs.find(lm.id);
  if (h != lm.host->obs.end() && h->second.has_right)
    out.push_back({lm.host, 1, true, &h->second});
  // The window is in time order: start after the host.
  auto first = std::upper_bound(
      window_.begin(), window_.end(), lm.host->t,
      [](TimeNs t, const std::unique_ptr<FrameState>& f) { return t < f->t; });
  for (auto fi = first; fi != window_.end(); ++fi) {
    const auto& f = *fi;
    auto it = f->obs.find(lm.id);
    if (it == f->obs.end()) continue;
    out.push_back({f.get(), 0, false, &it->second});
    if (it->second.has_right) out.push_back({f.get(), 1, false, &it->second});
  }
  return out;
}

void Estimator::imageVelocity(const FeatureObservation& o, bool right, Vec2* v0,
                              Vec2* v1) const {
  // The correction moves an observation taken at t + td back to t: the mean velocity over
  // that interval, the velocity at t + td / 2. The backward difference is centred dt/2
  // before the observation, the forward one dt/2 after it: interpolated linearly in time to
  // t + td / 2, v(td) = (b + f) / 2 + td (b - f) / (2 dt) (dt: the smoothed frame interval).
  const Vec2 b = right ? o.vel_right : o.vel_left;
  const Vec2 f = right ? o.fwd_right : o.fwd_left;
  v1->setZero();
  if (!o.has_velocity) {
    *v0 = o.has_forward ? f : Vec2::Zero();
  } else if (!o.has_forward) {
    *v0 = b;
  } else {
    *v0 = 0.5 * (b + f);
    *v1 = (b - f) / (2.0 * frame_dt_);
  }
}

void Estimator::bearingVelocity(const Landmark& lm, Vec3* f0, Vec3* f1) const {
  auto h = lm.host->obs.find(lm.id);
  const bool forward = h != lm.host->obs.end() && h->second.has_forward;
  if (lm.bv_valid && lm.bv_forward == forward && lm.bv_frame_dt == frame_dt_) {
    *f0 = lm.bv_f0;
    *f1 = lm.bv_f1;
    return;
  }
  f0->setZero();
  f1->setZero();
  if (h == lm.host->obs.end()) return;
  Vec2 v0, v1;
  imageVelocity(h->second, false, &v0, &v1);
  // d(unit bearing)/d(pixel) by forward differences of the unprojection (1 ms of motion).
  const double eps = 1e-3;
  auto dir = [&](const Vec2& v, Vec3* out) {
    Vec3 f;
    if (v.squaredNorm() == 0.0 || !rig_.stereo.camera(0).unproject(h->second.uv_left + eps * v, &f))
      return;
    const Vec3 d = (f.normalized() - lm.bearing) / eps;
    if (d.allFinite()) *out = d;
  };
  dir(v0, f0);
  dir(v1, f1);
  lm.bv_valid = true;
  lm.bv_forward = forward;
  lm.bv_frame_dt = frame_dt_;
  lm.bv_f0 = *f0;
  lm.bv_f1 = *f1;
}

ceres::CostFunction* Estimator::makeVisualCost(Landmark& lm, const VisualTerm& v) const {
  const auto& st = rig_.stereo;
  if (cfg_.time_offset_estimate) {
    Vec3 f0, f1;
    bearingVelocity(lm, &f0, &f1);
    const bool right = v.host_right || v.cam == 1;
    Vec2 z0, z1;
    imageVelocity(*v.obs, right, &z0, &z1);
    if (v.host_right)
      return new StereoReprojectionTdFactor(&st.camera(1), st.T_c1_c0(), lm.bearing, f0,
                                            v.obs->uv_right, z0, v.obs->cov_right,
                                            estimatesRightOffset(), f1, z1);
    return new ReprojectionTdFactor(&st.camera(v.cam), st.T_b_c(0), st.T_b_c(v.cam),
                                    lm.bearing, f0, right ? v.obs->uv_right : v.obs->uv_left,
                                    z0, right ? v.obs->cov_right : v.obs->cov_left,
                                    right && estimatesRightOffset(), f1, z1);
  }
  if (v.host_right)
    return new StereoReprojectionFactor(&st.camera(1), st.T_c1_c0(), lm.bearing,
                                        v.obs->uv_right, v.obs->cov_right);
  return new ReprojectionFactor(&st.camera(v.cam), st.T_b_c(0), st.T_b_c(v.cam), lm.bearing,
                                v.cam == 0 ? v.obs->uv_left : v.obs->uv_right,
                                v.cam == 0 ? v.obs->cov_left : v.obs->cov_right);
}

std::vector<double*> Estimator::visualParams(Landmark& lm, const VisualTerm& v) {
  if (cfg_.time_offset_estimate) {
    if (v.host_right && estimatesRightOffset()) return {&lm.inv_depth, &td_.x, &dtr_.x};
    if (v.host_right) return {&lm.inv_depth, &td_.x};
    if (v.cam == 1 && estimatesRightOffset())
      return {lm.host->pose.data(), v.target->pose.data(), &lm.inv_depth, &td_.x, &dtr_.x};
    return {lm.host->pose.data(), v.target->pose.data(), &lm.inv_depth, &td_.x};
  }
  if (v.host_right) return {&lm.inv_depth};
  return {lm.host->pose.data(), v.target->pose.data(), &lm.inv_depth};
}

void Estimator::forEachResidual(bool with_loss, const ResidualSink& add) {
  if (prior_) add(prior_->makeCost(), nullptr, prior_->params());
  for (size_t k = 1; k < window_.size(); ++k) {
    FrameState* a = window_[k - 1].get();
    FrameState* b = window_[k].get();
    add(new ImuFactor(b->imu_from_prev, g_w_), nullptr,
        {a->pose.data(), a->sb.data(), b->pose.data(), b->sb.data()});
    add(new BiasRandomWalkFactor(imu_calib_.gyro_random_walk, imu_calib_.accel_random_walk,
                                 b->imu_from_prev->dt()),
        nullptr, {a->sb.data(), b->sb.data()});
    if (cfg_.zupt_enabled && b->is_static)
      add(new ZeroMotionFactor(cfg_.zupt_sigma_p, cfg_.zupt_sigma_rot, cfg_.zupt_sigma_v),
          nullptr, {a->pose.data(), b->pose.data(), b->sb.data()});
  }
  for (auto& [id, lm] : landmarks_)
    for (const auto& v : visualTerms(lm))
      add(makeVisualCost(lm, v), with_loss ? loss_.get() : nullptr, visualParams(lm, v));
}

void Estimator::buildProblem(ceres::Problem* problem, bool with_loss) {
  for (auto& f : window_) {
    problem->AddParameterBlock(f->pose.data(), kPoseSize, pose_manifold_.get());
    problem->AddParameterBlock(f->sb.data(), kSpeedBiasSize);
  }
  if (cfg_.time_offset_estimate) problem->AddParameterBlock(&td_.x, 1);
  if (estimatesRightOffset()) problem->AddParameterBlock(&dtr_.x, 1);
  forEachResidual(with_loss, [&](ceres::CostFunction* cost, ceres::LossFunction* loss,
                                 const std::vector<double*>& params) {
    problem->AddResidualBlock(cost, loss, params);
  });
}

void Estimator::solveWindow() {
  WindowSolver ws;
  std::unordered_map<const double*, int> index;
  for (auto& f : window_) {
    index[f->pose.data()] = ws.addState(f->pose.data(), kPoseSize, pose_manifold_.get());
    index[f->sb.data()] = ws.addState(f->sb.data(), kSpeedBiasSize);
  }
  if (cfg_.time_offset_estimate) index[&td_.x] = ws.addState(&td_.x, 1);
  if (estimatesRightOffset()) index[&dtr_.x] = ws.addState(&dtr_.x, 1);
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  forEachResidual(true, [&](ceres::CostFunction* cost, ceres::LossFunction* loss,
                            const std::vector<double*>& params) {
    owned.emplace_back(cost);
    std::vector<int> ids;
    for (double* p : params) {
      auto it = index.find(p);
      if (it == index.end()) it = index.emplace(p, -1 - ws.addLandmark(p)).first;  // inv depth
      ids.push_back(it->second);
    }
    ws.addResidual(cost, loss, ids);
  });
  WindowSolverOptions o;
  o.max_iterations = cfg_.max_iterations;
  o.function_tolerance = cfg_.function_tolerance;
  o.initial_trust_region_radius = cfg_.initial_trust_region_radius;
  o.max_time_s = cfg_.max_solver_time_s;
  if (tight_solve_) {
    o.function_tolerance = 1e-14;
    o.parameter_tolerance = 1e-14;
  }
  const WindowSolverSummary s = ws.solve(o);
  timers_.add("landmark_elimination", s.linear_solver_ms);
  stats_.last_iterations = s.iterations;
  stats_.last_final_cost = s.final_cost;
}

void Estimator::solve() {
  ScopedTimer timer(&timers_, "optimization");
  if (cfg_.solver_engine == "gvio") {
    solveWindow();
  } else {
    solveCeres();
  }
  if (cfg_.time_offset_estimate) {
    const double m = cfg_.time_offset_max_abs_s;
    td_.x = std::clamp(td_.x, -m, m);
    dtr_.x = std::clamp(dtr_.x, -m, m);
  }
}

void Estimator::solveCeres() {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  buildProblem(&problem, true);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& [id, lm] : landmarks_)
    if (problem.HasParameterBlock(&lm.inv_depth)) ordering->AddElementToGroup(&lm.inv_depth, 0);
  for (auto& f : window_) {
    ordering->AddElementToGroup(f->pose.data(), 1);
    ordering->AddElementToGroup(f->sb.data(), 1);
  }
  if (cfg_.time_offset_estimate) ordering->AddElementToGroup(&td_.x, 1);
  if (estimatesRightOffset()) ordering->AddElementToGroup(&dtr_.x, 1);
  ceres::Solver::Options opts;
  opts.minimizer_type = ceres::TRUST_REGION;
  opts.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  opts.linear_solver_type =
      cfg_.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  opts.linear_solver_ordering = ordering;
  opts.max_num_iterations = cfg_.max_iterations;
  opts.function_tolerance = cfg_.function_tolerance;
  opts.initial_trust_region_radius = cfg_.initial_trust_region_radius;
  opts.max_solver_time_in_seconds = cfg_.max_solver_time_s;
  opts.num_threads = cfg_.num_threads;
  opts.logging_type = ceres::SILENT;
  opts.dense_linear_algebra_library_type =
      cfg_.dense_backend == "lapack" ? ceres::LAPACK : ceres::EIGEN;
  if (tight_solve_) {
    opts.function_tolerance = 1e-14;
    opts.gradient_tolerance = 1e-16;
    opts.parameter_tolerance = 1e-14;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  timers_.add("landmark_elimination", summary.linear_solver_time_in_seconds * 1e3);
  stats_.last_iterations = static_cast<int>(summary.iterations.size());
  stats_.last_final_cost = summary.final_cost;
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
  const int iters = cfg_.max_iterations;
  const double time = cfg_.max_solver_time_s;
  cfg_.max_iterations = 50;
  cfg_.max_solver_time_s = 10.0;
  tight_solve_ = true;
  solve();
  std::unordered_map<const FrameState*, std::array<double, 7>> before;
  for (const auto& w : window_) before[w.get()] = w->pose;
  const long marg_before = stats_.marginalizations;
  maintainWindow();
  if (stats_.marginalizations > marg_before) {
    solve();
    for (const auto& w : window_)
      stats_.marg_max_shift = std::max(
          stats_.marg_max_shift, poseMinus(w->pose.data(), before.at(w.get()).data()).norm());
  }
  cfg_.max_iterations = iters;
  cfg_.max_solver_time_s = time;
  tight_solve_ = false;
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
    const TimeNs oldest = init_frames_.empty() ? (imu_.empty() ? 0 : imu_.back().t)
                                               : init_frames_.front().t;
    keep_from = oldest - secToNs(cfg_.init_standstill_window_s + 0.1);
  }
  auto it = std::lower_bound(imu_.begin(), imu_.end(), keep_from,
                             [](const ImuSample& s, TimeNs t) { return s.t < t; });
  if (it != imu_.begin()) imu_.erase(imu_.begin(), it - 1);
}

}  // namespace gvio
