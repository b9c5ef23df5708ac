#include "gvio/backend/estimator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "gvio_testing/backend_sim.hpp"
#include "gvio_testing/chi2.hpp"

namespace gvio {
namespace {

using backend_test::SimOptions;
using backend_test::SimRun;

// Iteration-limited (no wall-time limit), so results do not depend on the machine's load.
// The first valid state after initialization, the truth at its time, and the angle (rad)
// between their gravity directions in the body frame (the roll/pitch error).
struct FirstPose {
  State est, truth;
  double tilt = 0.0;
};
FirstPose firstPose(const SimRun& run, const std::vector<State>& states) {
  FirstPose f;
  f.est = *std::find_if(states.begin(), states.end(), [](const State& s) { return s.valid; });
  f.truth = backend_test::trueState(run, f.est.t);
  const Vec3 g_est = f.est.T_w_b.rotation().transpose() * Vec3::UnitZ();
  const Vec3 g_true = f.truth.T_w_b.rotation().transpose() * Vec3::UnitZ();
  f.tilt = std::acos(std::min(1.0, g_est.dot(g_true)));
  return f;
}

BackendConfig testConfig() {
  BackendConfig cfg;
  cfg.max_solver_time_s = 100.0;
  return cfg;
}

// The simulated IMU here follows its datasheet model exactly (no bias steps, scale or
// misalignment): tests of the solver's and the covariance's exactness use the datasheet
// bias walk (the shipped bias_walk_scale of 100 absorbs real IMUs' model errors and makes
// the covariance conservative, NEES 3.8 on LatestPoseNeesIsConsistent's data).
BackendConfig exactModelConfig() {
  BackendConfig cfg = testConfig();
  cfg.bias_walk_scale = 1.0;
  return cfg;
}

TEST(Estimator, ThirtySecondsMediumMotionAte) {
  SimOptions o;
  o.duration_s = 30.0;
  o.seed = 11;
  const SimRun run = backend_test::simulate(o);
  BackendConfig cfg = testConfig();
  Estimator est(run.rig, cfg);
  const auto t0 = std::chrono::steady_clock::now();
  int diverged = 0;
  const auto states = backend_test::runEstimator(run, &est, [&](const State&) {
    if (est.status() == EstimatorStatus::kDiverged) ++diverged;
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto ate = backend_test::ate(run, states);
  const State last = states.back();
  const State truth = backend_test::trueState(run, last.t);
  const auto& st = est.stats();
  std::printf("ATE rmse %.4f m max %.4f m over %d states, %.2f s wall (%.2f ms/frame)\n", ate.rmse,
              ate.max, ate.matched, wall, 1e3 * wall / states.size());
  std::printf("init %s at %.3f s; bg err %.5f (true %.5f) ba err %.4f (true %.4f)\n",
              st.init_method.c_str(), nsToSec(st.init_time), (last.b_g - truth.b_g).norm(),
              truth.b_g.norm(), (last.b_a - truth.b_a).norm(), truth.b_a.norm());
  std::printf(
      "states %d kf %d lm %d vis %d prior dim %d rank %d cond %.3g (max %.3g) outliers %ld "
      "lm dropped %ld marg %ld dropped frames %ld reint %ld\n",
      st.num_states, st.num_keyframes, st.num_landmarks, st.num_visual_factors, st.prior_dim,
      st.prior_rank, st.prior_condition, st.prior_max_condition, st.outliers_dropped,
      st.landmarks_dropped, st.marginalizations, st.frames_dropped, st.reintegrations);
  std::printf("%s", est.timers().table().c_str());
  EXPECT_EQ(diverged, 0);
  EXPECT_LT(ate.rmse, 0.03);
  EXPECT_GT(ate.matched, static_cast<int>(run.frames.size()) - 25);
}

// backend.solver.engine: the structure-exploiting WindowSolver and Ceres' DENSE_SCHUR solve
// the same windows; over 10 s of simulated landmarks both trajectories stay within a
// millimetre of each other and equally close to the truth.
TEST(Estimator, WindowSolverEngineMatchesCeres) {
  SimOptions o;
  o.duration_s = 10.0;
  o.seed = 5;
  const SimRun run = backend_test::simulate(o);
  std::vector<State> out[2];
  double rmse[2];
  const char* engines[2] = {"ceres", "gvio"};
  for (int e = 0; e < 2; ++e) {
    BackendConfig cfg = exactModelConfig();
    cfg.solver_engine = engines[e];
    Estimator est(run.rig, cfg);
    out[e] = backend_test::runEstimator(run, &est);
    rmse[e] = backend_test::ate(run, out[e]).rmse;
  }
  ASSERT_EQ(out[0].size(), out[1].size());
  double max_diff = 0.0;
  for (size_t k = 0; k < out[0].size(); ++k) {
    ASSERT_EQ(out[0][k].valid, out[1][k].valid);
    if (!out[0][k].valid) continue;
    max_diff =
        std::max(max_diff, (out[0][k].T_w_b.translation() - out[1][k].T_w_b.translation()).norm());
  }
  std::printf("ATE ceres %.5f m, gvio %.5f m; max position difference %.2e m\n", rmse[0], rmse[1],
              max_diff);
  EXPECT_LT(rmse[1], 0.03);
  EXPECT_NEAR(rmse[1], rmse[0], 0.002);
  EXPECT_LT(max_diff, 0.005);
}

TEST(Estimator, StandstillStartInitializesWithinOneSecond) {
  SimOptions o;
  o.duration_s = 4.0;
  o.standstill_s = 2.0;
  o.seed = 3;
  const SimRun run = backend_test::simulate(o);
  Estimator est(run.rig, testConfig());
  const auto states = backend_test::runEstimator(run, &est);
  ASSERT_TRUE(est.initialized());
  EXPECT_EQ(est.stats().init_method, "standstill");
  EXPECT_LE(est.stats().init_data_s, 1.0);
  // Roll/pitch from gravity (the accel bias tilts it by ~|b_a|/g) and gyro bias from the mean.
  const auto [first, truth, tilt] = firstPose(run, states);
  std::printf("standstill init at %.3f s: tilt err %.4f rad, bg err %.2e (true |bg| %.2e)\n",
              nsToSec(est.stats().init_time), tilt, (first.b_g - truth.b_g).norm(),
              truth.b_g.norm());
  EXPECT_LT(tilt, 0.02);
  EXPECT_LT((first.b_g - truth.b_g).norm(), 1e-3);
  EXPECT_LT(first.v_w.norm(), 1e-9);
  // ...and it then tracks the start of the motion.
  EXPECT_LT(backend_test::ate(run, states).rmse, 0.03);
  EXPECT_EQ(est.status(), EstimatorStatus::kTracking);
}

TEST(Estimator, MovingStartInitializesWithinOneSecond) {
  SimOptions o;
  o.duration_s = 2.0;
  o.seed = 4;
  const SimRun run = backend_test::simulate(o);
  Estimator est(run.rig, testConfig());
  const auto states = backend_test::runEstimator(run, &est);
  ASSERT_TRUE(est.initialized());
  EXPECT_EQ(est.stats().init_method, "moving");
  EXPECT_LE(est.stats().init_data_s, 1.0);
  const auto [first, truth, tilt] = firstPose(run, states);
  // Velocity in the body frame (the world yaw is arbitrary).
  const Vec3 v_err = first.T_w_b.rotation().transpose() * first.v_w -
                     truth.T_w_b.rotation().transpose() * truth.v_w;
  std::printf("moving init at %.3f s: tilt err %.4f rad, v err %.3f m/s (|v| %.2f), bg err %.2e\n",
              nsToSec(est.stats().init_time), tilt, v_err.norm(), truth.v_w.norm(),
              (first.b_g - truth.b_g).norm());
  EXPECT_LT(tilt, 0.03);
  EXPECT_LT(v_err.norm(), 0.1);
  EXPECT_LT((first.b_g - truth.b_g).norm(), 5e-3);
}

TEST(Estimator, WindowWithMarginalizationAgreesWithBatch) {
  SimOptions o;
  o.duration_s = 3.0;
  o.frame_rate_hz = 10.0;
  o.seed = 8;
  const SimRun run = backend_test::simulate(o);
  // Every frame a keyframe: no frame is dropped, so the window differs from the batch only
  // by marginalization (linearization at the first estimates).
  BackendConfig win_cfg = exactModelConfig();
  win_cfg.num_recent = 4;
  win_cfg.max_keyframes = 8;
  win_cfg.max_iterations = 20;
  win_cfg.function_tolerance = 1e-8;  // compare converged solutions, not early stops
  win_cfg.lm_max_per_frame = 0;       // every stereo feature (as before the landmark budget)
  win_cfg.kf_max_interval_s = 0.0;
  BackendConfig batch_cfg = win_cfg;
  batch_cfg.num_recent = 1000;
  batch_cfg.max_keyframes = 1000;
  Estimator win(run.rig, win_cfg), batch(run.rig, batch_cfg);
  State init = backend_test::trueState(run, 0);
  init.b_g.setZero();
  init.b_a.setZero();
  win.initializeWith(init);
  batch.initializeWith(init);
  const auto sw = backend_test::runEstimator(run, &win);
  const auto sb = backend_test::runEstimator(run, &batch);
  EXPECT_GT(win.stats().marginalizations, 15);
  EXPECT_EQ(batch.stats().marginalizations, 0);
  const State a = sw.back(), b = sb.back();
  const State truth = backend_test::trueState(run, b.t);
  const double dp = (a.T_w_b.translation() - b.T_w_b.translation()).norm();
  const double dr = so3::log(Quat(a.T_w_b.so3().conjugate() * b.T_w_b.so3())).norm();
  const double err_batch = (b.T_w_b.translation() - truth.T_w_b.translation()).norm();
  std::printf(
      "window vs batch (last pose): dp %.4f m, dR %.5f rad; batch err %.4f m, window "
      "err %.4f m; marginalizations %ld, prior dim %d\n",
      dp, dr, err_batch, (a.T_w_b.translation() - truth.T_w_b.translation()).norm(),
      win.stats().marginalizations, win.stats().prior_dim);
  // Tolerance: the window loses the long-track constraints of marginalized landmarks (they
  // are re-triangulated in a newer keyframe), ~1 cm over these 3 s.
  EXPECT_LT(dp, 0.015);
  EXPECT_LT(dr, 0.002);
}

// Converge, marginalize, re-solve: with every block linearized at the current estimate the
// Schur-complement prior reproduces the removed factors' gradient and Hessian, so the
// optimum must not move. With FEJ, older prior blocks keep their first-estimate Jacobians,
// which shifts the optimum slightly along weakly observed (gauge-like) directions.
TEST(Estimator, MarginalizationPreservesTheOptimum) {
  SimOptions o;
  o.duration_s = 2.5;
  o.frame_rate_hz = 10.0;
  o.seed = 9;
  const SimRun run = backend_test::simulate(o);
  State init = backend_test::trueState(run, 0);
  init.b_g.setZero();
  init.b_a.setZero();
  for (bool fej : {false, true}) {
    BackendConfig cfg = testConfig();
    cfg.num_recent = 3;
    cfg.max_keyframes = 3;
    cfg.kf_max_interval_s = 0.0;
    cfg.debug_check_marginalization = true;
    cfg.marg_fej = fej;
    Estimator est(run.rig, cfg);
    est.initializeWith(init);
    backend_test::runEstimator(run, &est);
    std::printf("fej %d: marginalizations %ld, largest state shift after marginalization %.2e\n",
                fej, est.stats().marginalizations, est.stats().marg_max_shift);
    EXPECT_GT(est.stats().marginalizations, 10);
    EXPECT_LT(est.stats().marg_max_shift, fej ? 1e-2 : 1e-4);
  }
}

// The NEES bands (Wilson-Hilferty chi-square quantiles: gvio_testing/chi2.hpp).
using test_support::chi2Quantile;

TEST(Estimator, LatestPoseNeesIsConsistent) {
  SimOptions o;
  o.duration_s = 15.0;
  o.seed = 21;
  const SimRun run = backend_test::simulate(o);
  // Without the time-offset states (the data has no offset): with them the NEES is 7.7,
  // just above the band (docs/backend.md, "Time offset").
  BackendConfig cfg = exactModelConfig();
  cfg.time_offset_estimate = false;
  Estimator est(run.rig, cfg);
  State init = backend_test::trueState(run, 0);
  init.b_g.setZero();
  init.b_a.setZero();
  est.initializeWith(init);
  // NEES of the latest pose, e = (t_true - t_est, Log(R_est^T R_true)), against the 6x6
  // covariance from the window's Hessian, sampled every 10th frame (0.5 s) after 1 s.
  std::vector<double> nees;
  int frame = 0;
  double fast_ms = 0.0, ceres_ms = 0.0;
  backend_test::runEstimator(run, &est, [&](const State& s) {
    if (++frame % 10 != 0 || nsToSec(s.t) < 1.0) return;
    Eigen::Matrix<double, 6, 6> C, C_ceres;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(est.latestPoseCovariance(&C));
    const auto t1 = std::chrono::steady_clock::now();
    ASSERT_TRUE(est.poseCovarianceCeres(&C_ceres));
    fast_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    ceres_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    // The fast path (WindowSolver::marginalCovariance) is the Ceres-Jacobian one.
    EXPECT_LT((C - C_ceres).norm(), 1e-6 * C_ceres.norm()) << C << "\n\n" << C_ceres;
    const State truth = backend_test::trueState(run, s.t);
    Vec6 e;
    e.head<3>() = truth.T_w_b.translation() - s.T_w_b.translation();
    e.tail<3>() = so3::log(Quat(s.T_w_b.so3().conjugate() * truth.T_w_b.so3()));
    nees.push_back(e.dot(C.ldlt().solve(e)));
  });
  ASSERT_GT(nees.size(), 20u);
  double mean = 0.0;
  for (double v : nees) mean += v;
  mean /= nees.size();
  const double k = static_cast<double>(nees.size());
  const double lo = chi2Quantile(6.0 * k, -1.959964) / k;
  const double hi = chi2Quantile(6.0 * k, 1.959964) / k;
  std::printf(
      "average NEES %.2f over %zu samples; 95%% band [%.2f, %.2f] (6 dof); covariance "
      "%.2f ms (Ceres path %.2f ms) a call\n",
      mean, nees.size(), lo, hi, fast_ms / k, ceres_ms / k);
  // Measured 5.37 (band [4.79, 7.35]). It was 7.77 (overconfident) before the landmark budget
  // (landmark.max_per_frame): with every stereo feature a landmark it is 7.99 under the
  // current solver settings; 4.89 / 5.15 with a budget of 100 under the new / old solver.
  EXPECT_GT(mean, lo);
  EXPECT_LT(mean, hi);
}

// Issue #6 at the back-end: during a 2 s standstill, 40% of the tracks belong to a "body"
// sliding sideways at 20 px/s (left and right together: a consistent moving object). The
// standstill initializer (median image motion) and the zero-velocity update hold the state:
// the body's observations fail the chi-square test instead of pulling the pose.
TEST(Estimator, ZeroVelocityHoldsAStandstillWithAMovingObject) {
  SimOptions o;
  o.duration_s = 3.0;
  o.standstill_s = 2.0;
  o.seed = 3;
  // KLT-like pixel noise: a tracked feature of a still image moves by ~0.03 px between frames
  // (the simulator's independent 0.5 px per frame would hide any standstill from the image test).
  o.pixel_sigma = 0.05;
  SimRun run = backend_test::simulate(o);
  for (auto& f : run.frames) {
    const double t = nsToSec(f.t);
    if (t < 0.2 || t > 2.0) continue;
    for (auto& ob : f.features) {
      if (ob.id % 5 >= 2) continue;
      const Vec2 shift(20.0 * (t - 0.2), 0.0);
      ob.uv_left += shift;
      ob.uv_right += shift;
    }
  }
  auto drift = [&](const BackendConfig& cfg, long* static_frames, bool bad_start = false) {
    Estimator est(run.rig, cfg);
    if (bad_start) {
      // A wrong start (as the old mean-motion initializer's): the true state at rest but
      // moving at 0.5 m/s.
      State init = backend_test::trueState(run, 0);
      init.v_w = Vec3(0.5, 0.0, 0.0);
      est.initializeWith(init);
    }
    const auto states = backend_test::runEstimator(run, &est);
    const State* first = nullptr;
    double d = 0.0;
    for (const auto& s : states) {
      if (!s.valid || nsToSec(s.t) > o.standstill_s) continue;
      if (!first) first = &s;
      d = std::max(d, (s.T_w_b.translation() - first->T_w_b.translation()).norm());
    }
    *static_frames = est.stats().static_frames;
    EXPECT_EQ(est.stats().init_method, bad_start ? "given" : "standstill");
    return d;
  };
  long static_on = 0, static_off = 0;
  BackendConfig off = testConfig();
  off.zupt_enabled = false;
  const double d_on = drift(testConfig(), &static_on), d_off = drift(off, &static_off);
  long static_bad_on = 0, static_bad_off = 0;
  const double b_on = drift(testConfig(), &static_bad_on, true);
  const double b_off = drift(off, &static_bad_off, true);
  std::printf(
      "moving object during standstill: drift %.4f m with ZUPT (%ld static frames), "
      "%.4f m without; after a 0.5 m/s wrong start %.4f m with ZUPT, %.4f m without\n",
      d_on, static_on, d_off, b_on, b_off);
  EXPECT_LT(d_on, 0.01);
  EXPECT_GE(static_on, 25);  // 0.5-2.0 s at 20 Hz: 30 frames
  EXPECT_LE(d_on, d_off + 1e-3);
  EXPECT_LT(b_on, 0.05);
  EXPECT_LE(b_on, b_off + 1e-3);
}

TEST(Estimator, GrossOutliersAreDropped) {
  SimOptions o;
  o.duration_s = 6.0;
  o.seed = 13;
  o.outlier_fraction = 0.03;
  const SimRun run = backend_test::simulate(o);
  Estimator est(run.rig, testConfig());
  const auto states = backend_test::runEstimator(run, &est);
  const double rmse = backend_test::ate(run, states).rmse;
  std::printf("3%% outliers: ATE %.4f m, observations dropped %ld, landmarks dropped %ld\n", rmse,
              est.stats().outliers_dropped, est.stats().landmarks_dropped);
  EXPECT_GT(est.stats().outliers_dropped, 100);
  EXPECT_LT(rmse, 0.03);
  EXPECT_EQ(est.status(), EstimatorStatus::kTracking);
}

TEST(Estimator, ReportsLostAndResets) {
  SimOptions o;
  o.duration_s = 2.0;
  o.seed = 2;
  SimRun run = backend_test::simulate(o);
  for (size_t k = 20; k < run.frames.size(); ++k) run.frames[k].features.clear();  // blind
  BackendConfig cfg = testConfig();
  cfg.lost_frames = 5;
  Estimator est(run.rig, cfg);
  est.initializeWith(backend_test::trueState(run, 0));
  backend_test::runEstimator(run, &est);
  EXPECT_EQ(est.status(), EstimatorStatus::kLost);
  est.reset();
  EXPECT_FALSE(est.initialized());
  EXPECT_EQ(est.status(), EstimatorStatus::kUninitialized);
  EXPECT_EQ(est.stats().num_landmarks, 0);
  // NaN IMU samples are skipped, not integrated.
  ImuSample bad;
  bad.t = 1;
  bad.gyro = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  est.addImu(bad);
  const State s = est.addFrame(run.frames[0]);
  EXPECT_FALSE(s.valid);
}

// restartFromLatest after a blind stretch: the new window starts at the last state
// propagated by the IMU, in the same world frame (no alignment needed against the truth the
// estimator was started from), and keeps tracking; a plain reset() would re-initialize.
TEST(Estimator, RestartFromLatestContinuesInTheSameWorldFrame) {
  SimOptions o;
  o.duration_s = 6.0;
  o.seed = 4;
  SimRun run = backend_test::simulate(o);
  for (size_t k = 40; k < 50 && k < run.frames.size(); ++k) run.frames[k].features.clear();
  BackendConfig cfg = testConfig();
  cfg.lost_frames = 5;
  Estimator est(run.rig, cfg);
  est.initializeWith(backend_test::trueState(run, run.frames[0].t));
  int restarts = 0;
  double first_err = -1, max_err = 0;
  bool after = false;
  backend_test::runEstimator(run, &est, [&](const State& s) {
    if (est.status() == EstimatorStatus::kLost) {
      EXPECT_TRUE(est.restartFromLatest());
      EXPECT_FALSE(est.initialized());
      ++restarts;
      after = true;
      return;
    }
    if (!after || !s.valid) return;
    const double err =
        (s.T_w_b.translation() - backend_test::trueState(run, s.t).T_w_b.translation()).norm();
    if (first_err < 0) first_err = err;
    max_err = std::max(max_err, err);
  });
  std::printf("restarts %d, init %s, first error after restart %.4f m, max after %.4f m\n",
              restarts, est.stats().init_method.c_str(), first_err, max_err);
  EXPECT_GE(restarts, 1);
  EXPECT_EQ(est.stats().init_method, "continued");
  EXPECT_EQ(est.status(), EstimatorStatus::kTracking);
  EXPECT_GE(first_err, 0.0);
  EXPECT_LT(first_err, 0.05);  // the same world frame: absolute error, no alignment
  EXPECT_LT(max_err, 0.10);
  // Without a valid state there is nothing to continue from.
  Estimator fresh(run.rig, testConfig());
  EXPECT_FALSE(fresh.restartFromLatest());
}

// backend.time_offset.*: images stamped 25 ms early (t_imu = t_cam + 0.025) and a right
// camera exposing 4 ms after the left, on fast motion. The online estimates converge to both
// offsets and the error stays small; without the estimation the same data costs over twice
// the error. (With the default loose bias walk, backend.imu.bias_walk_scale = 100, the gyro
// bias absorbs part of the offset: 21.0 ms is estimated here (session 10); with the datasheet
// walk, 24.5.)
TEST(Estimator, EstimatesTheCameraImuTimeOffsetAndTheRightDelay) {
  SimOptions o;
  o.motion = sim::MotionPreset::kFast;
  o.duration_s = 20.0;
  o.seed = 17;
  o.time_offset_s = 0.025;
  o.right_delay_s = 0.004;
  const SimRun run = backend_test::simulate(o);
  auto runWith = [&](bool estimate, double* td, double* dtr) {
    BackendConfig cfg = testConfig();
    cfg.time_offset_estimate = estimate;
    Estimator est(run.rig, cfg);
    const auto states = backend_test::runEstimator(run, &est, [](const State&) {});
    *td = est.timeOffset();
    *dtr = est.rightTriggerOffset();
    return backend_test::ate(run, states);
  };
  double td = 0, dtr = 0, td_off = 0, dtr_off = 0;
  const auto with = runWith(true, &td, &dtr);
  const auto without = runWith(false, &td_off, &dtr_off);
  std::printf(
      "time offset: estimated %.2f ms (true 25), right delay %.2f ms (true 4); ATE %.4f m "
      "with, %.4f m without the estimation\n",
      1e3 * td, 1e3 * dtr, with.rmse, without.rmse);
  // 21.0 ms measured (session 10): the default loose bias walk (backend.imu.bias_walk_scale
  // 100) lets the gyro bias absorb part of the offset (24.5 ms with the datasheet walk;
  // docs/backend.md). The band keeps a margin below that.
  EXPECT_NEAR(td, 0.025, 0.0055);
  EXPECT_NEAR(dtr, 0.004, 0.001);
  EXPECT_EQ(td_off, 0.0);
  EXPECT_LT(with.rmse, 0.04);
  EXPECT_LT(with.rmse, 0.5 * without.rmse);
}

TEST(BackendConfig, EveryParameterIsBoundWithDoc) {
  ConfigSchema schema;
  BackendConfig cfg;
  bindBackendConfig(schema, &cfg);
  EXPECT_GE(schema.keys().size(), 40u);
  for (const auto& k : schema.keys()) EXPECT_EQ(k.rfind("backend.", 0), 0u) << k;
  schema.loadYamlText("backend:\n  window:\n    num_recent: 4\n  loss:\n    cauchy_scale: 2.5\n",
                      "test");
  EXPECT_EQ(cfg.num_recent, 4);
  EXPECT_DOUBLE_EQ(cfg.cauchy_scale, 2.5);
  schema.applyOverride("backend.solver.linear_solver=sparse_schur");
  EXPECT_EQ(cfg.linear_solver, "sparse_schur");
  EXPECT_THROW(schema.applyOverride("backend.solver.linear_solver=cholesky"), std::exception);
  EXPECT_THROW(Estimator(eurocRig(),
                         [] {
                           BackendConfig c;
                           c.max_keyframes = 1;
                           return c;
                         }()),
               std::invalid_argument);
}

}  // namespace
}  // namespace gvio
