#include "gvio/backend/backend_config.hpp"

// The configuration keys as a table: one s.add(key, &field, doc, range) per parameter. The
// duplicates tool pairs these lines by shape with the other modules' tables; they are data.
namespace gvio {

namespace {

void bindWindowLandmarksAndSolver(ConfigSchema& s, BackendConfig* c, const std::string& p) {
  s.add(p + "window.num_recent", &c->num_recent, "most recent frames kept in the window",
        Range::between(1, 1000));
  s.add(p + "window.max_keyframes", &c->max_keyframes,
        "keyframes kept besides the recent frames (>= 2); the oldest is marginalized",
        Range::between(2, 1000));
  s.add(p + "keyframe.min_parallax_px", &c->kf_min_parallax_px,
        "rotation-compensated mean parallax to the last keyframe that makes a keyframe",
        Range::atLeast(0));
  s.add(p + "keyframe.min_tracked_ratio", &c->kf_min_tracked_ratio,
        "keyframe when fewer than this fraction of the last keyframe's features are tracked",
        Range::between(0, 1));
  s.add(p + "keyframe.min_tracked_landmarks", &c->kf_min_tracked_landmarks,
        "keyframe when fewer landmarks than this are observed", Range::between(0, 1000000));
  s.add(p + "keyframe.max_interval_s", &c->kf_max_interval_s, "keyframe at least this often (s)",
        Range::above(0));
  s.add(p + "landmark.min_depth", &c->lm_min_depth, "nearest triangulated depth accepted (m)",
        Range::above(0));
  s.add(p + "landmark.max_depth", &c->lm_max_depth, "farthest triangulated depth accepted (m)",
        Range::above(0));
  s.add(p + "landmark.max_stereo_error_px", &c->lm_max_stereo_error_px,
        "largest right-image reprojection error of a new stereo triangulation (px)",
        Range::above(0));
  s.add(p + "landmark.max_new_per_keyframe", &c->lm_max_new_per_keyframe,
        "most landmarks created in one keyframe", Range::between(0, 1000000));
  s.add(p + "landmark.max_per_frame", &c->lm_max_per_frame,
        "a keyframe creates landmarks until it observes this many (0: no budget); cost per "
        "frame grows with it",
        Range::between(0, 1000000));
  s.add(p + "landmark.grid_px", &c->lm_grid_px,
        "cell size (px) of the grid that spreads new landmarks (emptiest cell first)",
        Range::between(1, 100000));
  s.add(p + "loss.cauchy_scale", &c->cauchy_scale,
        "Cauchy loss scale on the whitened reprojection residual (sigmas)", Range::above(0));
  s.add(p + "outlier.chi2", &c->outlier_chi2,
        "chi-square threshold (2 dof) on the whitened residual; 5.991 = 95%", Range::above(0));
  s.add(p + "solver.max_iterations", &c->max_iterations, "Levenberg-Marquardt iterations",
        Range::between(1, 10000));
  s.add(p + "solver.function_tolerance", &c->function_tolerance,
        "stop when a step lowers the cost by less than this fraction of it (early stop)",
        Range::between(0, 1));
  s.add(p + "solver.initial_trust_region_radius", &c->initial_trust_region_radius,
        "first Levenberg-Marquardt trust-region radius (large: near Gauss-Newton steps)",
        Range::above(0));
  s.add(p + "solver.max_time_s", &c->max_solver_time_s,
        "wall-time safety limit of one solve (s); max_iterations is the normal bound",
        Range::above(0));
  s.addChoice(p + "solver.engine", &c->solver_engine, {"gvio", "ceres"},
              "window solver: gvio (structure-exploiting LM, window_solver.hpp) or ceres");
  s.addChoice(p + "solver.linear_solver", &c->linear_solver, {"dense_schur", "sparse_schur"},
              "Schur-complement linear solver (landmarks eliminated first)");
  s.add(p + "solver.num_threads", &c->num_threads, "Ceres threads", Range::between(1, 1024));
  s.addChoice(p + "solver.dense_backend", &c->dense_backend, {"eigen", "lapack"},
              "dense linear algebra of the reduced (Schur) system: Eigen or LAPACK/BLAS");
}

void bindImuTimeOffsetAndInit(ConfigSchema& s, BackendConfig* c, const std::string& p) {
  s.add(p + "imu.gravity", &c->gravity, "gravity magnitude (m/s^2), along -z of the world",
        Range::above(0, 100));
  s.add(p + "imu.noise_scale", &c->imu_noise_scale,
        "multiplies the calibration's IMU noise densities and random walks", Range::above(0));
  s.add(p + "imu.bias_walk_scale", &c->bias_walk_scale,
        "multiplies the calibration's bias random walks once more: lets the biases follow "
        "what a datasheet random walk cannot (bias steps, scale and misalignment errors)",
        Range::above(0));
  s.add(p + "imu.reintegrate_bg_threshold", &c->reintegrate_bg_threshold,
        "re-integrate a preintegration when the gyro bias moved more than this (rad/s)",
        Range::atLeast(0));
  s.add(p + "imu.reintegrate_ba_threshold", &c->reintegrate_ba_threshold,
        "re-integrate when the accel bias moved more than this (m/s^2)", Range::atLeast(0));
  s.add(p + "imu.max_gap_s", &c->max_imu_gap_s,
        "largest gap between the last IMU sample and a frame that is bridged (s)",
        Range::atLeast(0));
  s.add(p + "time_offset.estimate", &c->time_offset_estimate,
        "estimate the camera-IMU time offset online (t_imu = t_cam + offset, Kalibr's "
        "convention), one state of the window");
  s.add(p + "time_offset.initial_s", &c->time_offset_initial_s,
        "the offset's starting value and prior mean (s)", Range::between(-0.5, 0.5));
  s.add(p + "time_offset.prior_sigma_s", &c->time_offset_prior_sigma_s,
        "standard deviation of the offset's prior (s)", Range::above(0, 1));
  s.add(p + "time_offset.max_abs_s", &c->time_offset_max_abs_s,
        "the estimate is clamped to +- this (s)", Range::above(0, 1));
  s.add(p + "time_offset.estimate_right", &c->time_offset_estimate_right,
        "with time_offset.estimate: also estimate the right camera's trigger delay after the "
        "left (unsynchronised stereo cameras)");
  s.add(p + "time_offset.right_prior_sigma_s", &c->time_offset_right_prior_sigma_s,
        "standard deviation of the right camera's delay prior, around 0 (s)", Range::above(0, 1));
  s.add(p + "init.standstill_window_s", &c->init_standstill_window_s,
        "IMU history tested for standstill (s)", Range::above(0));
  s.add(p + "init.standstill_max_gyro_std", &c->init_standstill_max_gyro_std,
        "standstill when every gyro axis' std is below this (rad/s)", Range::atLeast(0));
  s.add(p + "init.standstill_max_accel_std", &c->init_standstill_max_accel_std,
        "standstill when every accel axis' std is below this (m/s^2)", Range::atLeast(0));
  s.add(p + "init.moving_frames", &c->init_moving_frames,
        "frames used by the visual-inertial alignment of a moving start", Range::between(2, 10000));
  s.add(p + "init.min_motion_px", &c->init_min_motion_px,
        "mean feature motion over the init frames separating a static from a moving start (px)",
        Range::atLeast(0));
  s.add(p + "init.min_features", &c->init_min_features,
        "stereo features a frame needs to take part in initialization", Range::between(0, 1000000));
  s.add(p + "init.prior_sigma_rp", &c->init_prior_sigma_rp, "prior sigma of roll/pitch (rad)",
        Range::above(0));
  s.add(p + "init.prior_sigma_yaw", &c->init_prior_sigma_yaw, "prior sigma of yaw (rad)",
        Range::above(0));
  s.add(p + "init.prior_sigma_p", &c->init_prior_sigma_p, "prior sigma of position (m)",
        Range::above(0));
  s.add(p + "init.prior_sigma_v", &c->init_prior_sigma_v, "prior sigma of velocity (m/s)",
        Range::above(0));
  s.add(p + "init.prior_sigma_bg", &c->init_prior_sigma_bg, "prior sigma of gyro bias (rad/s)",
        Range::above(0));
  s.add(p + "init.prior_sigma_ba", &c->init_prior_sigma_ba, "prior sigma of accel bias (m/s^2)",
        Range::above(0));
}

void bindZuptHealthAndMarginalization(ConfigSchema& s, BackendConfig* c, const std::string& p) {
  s.add(p + "zupt.enabled", &c->zupt_enabled,
        "zero-velocity update: a static frame (quiet IMU and still image) gets a zero-motion "
        "factor (identity relative pose, v = 0)");
  s.add(p + "zupt.window_s", &c->zupt_window_s,
        "time span of the standstill test (IMU samples and image displacement) (s)",
        Range::above(0));
  s.add(p + "zupt.max_gyro_std", &c->zupt_max_gyro_std,
        "static when every gyro axis' std over the window is below this (rad/s)",
        Range::atLeast(0));
  s.add(p + "zupt.max_accel_std", &c->zupt_max_accel_std,
        "static when every accel axis' std over the window is below this (m/s^2)",
        Range::atLeast(0));
  s.add(p + "zupt.max_motion_px", &c->zupt_max_motion_px,
        "static when the median left-image displacement of the tracked features over the "
        "window is below this (px; the median ignores moving objects on < 50% of the tracks)",
        Range::atLeast(0));
  s.add(p + "zupt.min_tracks", &c->zupt_min_tracks,
        "tracked features the image test needs (fewer: not static)", Range::between(0, 1000000));
  s.add(p + "zupt.sigma_p", &c->zupt_sigma_p,
        "zero-motion factor: sigma of the relative position (m)", Range::above(0));
  s.add(p + "zupt.sigma_rot", &c->zupt_sigma_rot,
        "zero-motion factor: sigma of the relative rotation (rad)", Range::above(0));
  s.add(p + "zupt.sigma_v", &c->zupt_sigma_v, "zero-motion factor: sigma of the velocity (m/s)",
        Range::above(0));
  s.add(p + "zupt.max_static_speed", &c->zupt_max_static_speed,
        "health: a static frame solved faster than this counts as a static-speed violation (m/s)",
        Range::atLeast(0));
  s.add(p + "health.max_velocity", &c->max_velocity, "diverged above this speed (m/s)",
        Range::above(0));
  s.add(p + "health.max_bias_g", &c->max_bias_g, "diverged above this gyro bias (rad/s)",
        Range::above(0));
  s.add(p + "health.max_bias_a", &c->max_bias_a, "diverged above this accel bias (m/s^2)",
        Range::above(0));
  s.add(p + "health.lost_min_landmarks", &c->lost_min_landmarks,
        "a frame observing fewer landmarks than this counts towards 'lost'",
        Range::between(0, 1000000));
  s.add(p + "health.lost_frames", &c->lost_frames,
        "consecutive such frames before status() reports lost", Range::between(1, 1000000));
  s.add(p + "marginalization.eigen_threshold", &c->marg_eigen_threshold,
        "relative eigenvalue (Jacobi-scaled prior Hessian) below which a direction is dropped",
        Range::between(0, 1));
  s.add(p + "marginalization.fej", &c->marg_fej,
        "linearize prior blocks at their first estimate (FEJ) in later marginalizations");
  s.add(p + "debug.check_marginalization", &c->debug_check_marginalization,
        "re-solve around each marginalization and record the state shift (tests only)");
}

}  // namespace

void bindBackendConfig(ConfigSchema& s, BackendConfig* c) {
  const std::string p = "backend.";
  bindWindowLandmarksAndSolver(s, c, p);
  bindImuTimeOffsetAndInit(s, c, p);
  bindZuptHealthAndMarginalization(s, c, p);
}

}  // namespace gvio
