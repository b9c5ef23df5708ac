// Estimator: initialization (standstill / moving / given / continued) and the zero-velocity test.
#include <algorithm>
#include <cmath>
#include <queue>

#include "gvio/backend/estimator.hpp"
#include "gvio/backend/estimator_internal.hpp"
#include "gvio/backend/initializer.hpp"
#include "gvio/backend/manifold.hpp"

namespace gvio {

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
  if (!estimateStereoPoses(rig_.stereo, frames, cfg_.init_min_features, cfg_.lm_max_stereo_error_px,
                           &T_b0_bk))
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

}  // namespace gvio
