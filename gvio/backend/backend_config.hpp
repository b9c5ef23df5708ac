#pragma once
// BackendConfig: every parameter of the sliding-window estimator, bound under "backend.".
#include <string>

#include "gvio/core/config.hpp"

namespace gvio {

struct BackendConfig {
  // Window (paper: 6 recent frames + up to 19 keyframes).
  int num_recent = 6;
  int max_keyframes = 19;
  // Keyframe policy, evaluated on arrival against the last keyframe.
  double kf_min_parallax_px = 12.0;
  double kf_min_tracked_ratio = 0.6;
  int kf_min_tracked_landmarks = 30;
  double kf_max_interval_s = 1.0;
  // Landmarks (stereo triangulation in the host keyframe).
  double lm_min_depth = 0.2;
  double lm_max_depth = 40.0;
  double lm_max_stereo_error_px = 3.0;
  int lm_max_new_per_keyframe = 150;
  // Landmark budget: a keyframe creates landmarks only until this many landmarks are observed
  // in it (0: no budget, every stereo feature up to max_new_per_keyframe). New ones are picked
  // in a grid of lm_grid_px cells, emptiest cell first, so they stay spread over the image.
  int lm_max_per_frame = 120;
  int lm_grid_px = 64;
  // Robust loss and outliers.
  double cauchy_scale = 1.0;           // in whitened units (sigmas)
  double outlier_chi2 = 5.991;         // 2 dof, 95%
  // Solver.
  int max_iterations = 8;
  // Early stop: a step that lowers the cost by less than this fraction ends the solve (Ceres'
  // function_tolerance). The cost is ~half the number of residuals, so 1e-4 stops once a step
  // gains less than ~0.05-0.1 (a fraction of a sigma along any direction).
  double function_tolerance = 1e-4;
  // Levenberg-Marquardt's first trust-region radius (Ceres' default 1e4). The window starts
  // from a good guess (previous solution + IMU prediction), where near-Gauss-Newton steps
  // converge in 1-2 iterations; with 1e4 the damping (diag(J^T J) / radius) slows the
  // correlated velocity/bias directions and LM crawls to the iteration cap. A failed step
  // still shrinks the radius.
  double initial_trust_region_radius = 1e8;
  // A safety net only: the solve is normally bounded by max_iterations. A tight wall-clock
  // limit makes results depend on machine load (0.05 s cost 4x in ATE on a loaded machine).
  double max_solver_time_s = 0.3;
  // Which solver runs the window: "gvio" (WindowSolver: dense states, landmarks eliminated
  // one by one, Ceres' LM rules; window_solver.hpp) or "ceres" (Ceres' DENSE/SPARSE_SCHUR,
  // linear_solver below). Same minimum and ATE; gvio is ~20% faster (docs/backend.md).
  std::string solver_engine = "gvio";
  std::string linear_solver = "dense_schur";
  int num_threads = 1;
  std::string dense_backend = "eigen";  // dense factorization of the reduced camera system
  // IMU.
  double gravity = 9.81;
  double imu_noise_scale = 1.0;        // multiplies the calibration's noise densities
  double bias_walk_scale = 100.0;      // multiplies the bias random walks (on top of noise_scale)
  double reintegrate_bg_threshold = 2e-3;  // rad/s
  double reintegrate_ba_threshold = 5e-2;  // m/s^2
  double max_imu_gap_s = 0.02;
  // Camera-IMU time offset td (Kalibr: t_imu = t_cam + td) estimated online as one state of
  // the window: observations corrected by their image velocity (ReprojectionTdFactor).
  bool time_offset_estimate = true;
  double time_offset_initial_s = 0.0;   // prior mean and starting value
  double time_offset_prior_sigma_s = 0.02;
  double time_offset_max_abs_s = 0.1;   // the estimate is clamped to +-this
  // The right camera's trigger delay after the left (unsynchronised stereo), on top of td.
  bool time_offset_estimate_right = true;
  double time_offset_right_prior_sigma_s = 0.005;
  // Initializer.
  double init_standstill_window_s = 0.5;
  // Standing still = static images AND IMU std below these. Real EuRoC MAVs vibrate on the
  // floor with rotors spinning: V1_01's first 4.7 s show gyro std up to 0.043 rad/s and
  // accel std up to 0.58 m/s^2, so tight IMU thresholds never fire there; the image test
  // (init_min_motion_px) is what tells standing from moving.
  double init_standstill_max_gyro_std = 0.1;   // rad/s
  double init_standstill_max_accel_std = 1.0;  // m/s^2
  int init_moving_frames = 10;
  double init_min_motion_px = 2.0;  // below: image static (standstill), above: moving start
  int init_min_features = 20;
  double init_prior_sigma_rp = 0.02;   // rad, roll/pitch of the first state
  double init_prior_sigma_yaw = 1e-3;  // rad (gauge)
  double init_prior_sigma_p = 1e-3;    // m (gauge)
  double init_prior_sigma_v = 0.1;     // m/s
  double init_prior_sigma_bg = 1e-2;   // rad/s (EuRoC-like biases: ~1e-2)
  double init_prior_sigma_ba = 0.2;    // m/s^2
  // Zero-velocity update (ZUPT, as OpenVINS): a frame is static when, over the last
  // zupt_window_s (to the oldest window frame that recent), the IMU is quiet (every axis' std
  // below the thresholds; defaults as the standstill initializer's, for EuRoC's vibrating
  // standstill) AND the MEDIAN left-image displacement of the tracked features is below
  // zupt_max_motion_px (scaled by the time covered / zupt_window_s). The median, not the mean:
  // moving objects covering less than half of the tracks do not hide a standstill. A static
  // frame gets a zero-motion factor to the previous state (identity relative pose, v = 0);
  // moving-object tracks then fail the chi-square test and are dropped.
  bool zupt_enabled = true;
  double zupt_window_s = 0.2;
  double zupt_max_gyro_std = 0.1;    // rad/s
  double zupt_max_accel_std = 1.0;   // m/s^2
  double zupt_max_motion_px = 0.3;   // median displacement over zupt_window_s
  int zupt_min_tracks = 20;          // tracked features the image test needs
  double zupt_sigma_p = 1e-3;        // m, relative position between consecutive states
  double zupt_sigma_rot = 1e-3;      // rad, relative rotation
  double zupt_sigma_v = 1e-2;        // m/s
  // Health: a static frame (test above) whose solved speed exceeds this counts as a
  // "static but moving" frame (BackendStats::static_speed_violations; drift sign).
  double zupt_max_static_speed = 0.1;  // m/s
  // Health checks (status()).
  double max_velocity = 30.0;
  double max_bias_g = 0.5;
  double max_bias_a = 3.0;
  int lost_min_landmarks = 6;
  // Kept at 5: a longer coast (40) helped on one dynamic sequence and hurt much more on the
  // hard suite's dyn-high (docs/pipeline.md, Recovery).
  int lost_frames = 5;
  // Marginalization prior: eigenvalues below this fraction of the largest are dropped.
  double marg_eigen_threshold = 1e-12;
  // First-estimate Jacobians: a block already in the prior is linearized at its first
  // estimate in later marginalizations (consistency); false relinearizes at the current one.
  bool marg_fej = true;
  // Test diagnostic: converge, marginalize, re-solve and record how far the states moved
  // (BackendStats::marg_max_shift; ~0 for a correct prior). Triples the solve cost.
  bool debug_check_marginalization = false;
};

void bindBackendConfig(ConfigSchema& schema, BackendConfig* cfg);

}  // namespace gvio
