// Run health: the ground-truth-free divergence verdict of report.json.
#include "gvio/pipeline/health.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace gvio {
namespace {

// 20 Hz, 1 m/s along x.
std::vector<StampedPose> straightLine(int n) {
  std::vector<StampedPose> t;
  for (int k = 0; k < n; ++k) t.push_back({secToNs(0.05 * k), SE3(Quat::Identity(), Vec3(0.05 * k, 0, 0))});
  return t;
}

TEST(Health, PlausibleTrajectoryIsOk) {
  const RunHealth h = assessHealth(straightLine(100), HealthInputs{}, HealthConfig{});
  EXPECT_EQ(h.status, "ok");
  EXPECT_FALSE(h.diverged);
  EXPECT_NEAR(h.max_speed_mps, 1.0, 1e-9);
  EXPECT_LT(h.max_accel_mps2, 1e-6);
  EXPECT_FALSE(h.has_ground_truth);
}

TEST(Health, JumpSpeedNaNAndStaticDriftAreDivergence) {
  auto jump = straightLine(100);
  for (size_t k = 50; k < jump.size(); ++k) jump[k].T_w_b.translation().y() += 2.0;  // 2 m jump
  RunHealth h = assessHealth(jump, HealthInputs{}, HealthConfig{});
  EXPECT_TRUE(h.diverged);
  EXPECT_EQ(h.status, "diverged");
  EXPECT_GT(h.max_speed_mps, 10.0);
  EXPECT_GT(h.max_accel_mps2, 50.0);

  auto nan = straightLine(10);
  nan[5].T_w_b.translation().x() = std::numeric_limits<double>::quiet_NaN();
  h = assessHealth(nan, HealthInputs{}, HealthConfig{});
  EXPECT_TRUE(h.diverged);
  EXPECT_EQ(h.nonfinite_poses, 1);

  // The sensors said "standing still" for 30 frames, the estimate moved at 1 m/s.
  HealthInputs drift;
  drift.static_frames = 30;
  drift.static_speed_violations = 30;
  drift.max_static_speed = 1.1;
  h = assessHealth(straightLine(100), drift, HealthConfig{});
  EXPECT_TRUE(h.diverged);
  ASSERT_EQ(h.reasons.size(), 1u);
  EXPECT_NE(h.reasons[0].find("static"), std::string::npos) << h.reasons[0];

  HealthInputs diverged_restart;
  diverged_restart.failures = 1;
  diverged_restart.failure_reasons = {"estimator diverged"};
  EXPECT_TRUE(assessHealth(straightLine(100), diverged_restart, HealthConfig{}).diverged);
}

TEST(Health, RestartForTrackingLossIsAWarningAndGroundTruthIsReportedBeside) {
  HealthInputs lost;
  lost.failures = 1;
  lost.failure_reasons = {"estimator lost"};
  const auto traj = straightLine(100);
  AteResult ate;
  ate.matched = traj.size();
  ate.gt_matched = traj;  // 4.95 m path
  ate.trans_m.rmse = 0.5;
  ate.trans_m.max = 1.0;
  const RunHealth h = assessHealth(traj, lost, HealthConfig{}, &ate);
  EXPECT_EQ(h.status, "warning");
  ASSERT_FALSE(h.reasons.empty());
  EXPECT_EQ(h.reasons.back(), "1 restart(s): 1 stitched");
  HealthInputs continued = lost;
  continued.failures = 3;
  continued.continued_restarts = 2;
  const RunHealth hc = assessHealth(traj, continued, HealthConfig{});
  ASSERT_FALSE(hc.reasons.empty());
  EXPECT_EQ(hc.reasons.back(), "3 restart(s): 1 stitched, 2 continued from the last state");
  EXPECT_FALSE(h.diverged);
  ASSERT_TRUE(h.has_ground_truth);
  EXPECT_NEAR(h.gt_path_m, 4.95, 1e-9);
  EXPECT_NEAR(h.relative_ate, 0.5 / 4.95, 1e-9);
  EXPECT_FALSE(h.ground_truth_ok);  // > 5% of the path
}

// Coverage: what the runner saw of the IMU and the frames (ns).
HealthInputs coverage(size_t processed, size_t with_pose, TimeNs imu0, TimeNs imu1) {
  HealthInputs in;
  in.frames_processed = processed;
  in.frames_with_pose = with_pose;
  in.imu_samples = imu1 >= imu0 ? 100 : 0;
  in.imu_first_t = imu0;
  in.imu_last_t = imu1;
  in.frame_first_t = secToNs(100.0);
  in.frame_last_t = secToNs(104.0);  // 81 frames at 20 Hz
  return in;
}

TEST(Health, ImuOutsideTheImagesOrLateAndMissingPosesAreNotOk) {
  // IMU in microseconds: 1000x smaller stamps, never overlapping; no pose at all.
  RunHealth h = assessHealth({}, coverage(81, 0, secToNs(0.1), secToNs(0.104)), HealthConfig{});
  EXPECT_EQ(h.status, "no_poses");
  ASSERT_EQ(h.reasons.size(), 2u);
  EXPECT_EQ(h.reasons[0],
            "IMU stamps [0.100000, 0.104000] s never overlap the image stamps [100.000000, "
            "104.000000] s (wrong units or clock?)");
  EXPECT_EQ(h.reasons[1], "no frame got a pose (81 processed; the estimator never initialized)");
  // No IMU at all.
  h = assessHealth({}, coverage(81, 0, 0, -1), HealthConfig{});
  EXPECT_EQ(h.reasons[0], "no IMU samples reached the estimator");
  // IMU starting 3.5 s late: 11 of 81 frames with a pose.
  h = assessHealth(straightLine(11), coverage(81, 11, secToNs(103.5), secToNs(104.0)), HealthConfig{});
  EXPECT_EQ(h.status, "warning");
  ASSERT_EQ(h.reasons.size(), 2u);
  EXPECT_EQ(h.reasons[0], "IMU starts 3.50 s after the first image (frames before it get no pose)");
  EXPECT_EQ(h.reasons[1], "poses for 14% of the processed frames (11 of 81)");
  // A low ratio alone (a short run's initialization) is success's business, not health's.
  h = assessHealth(straightLine(60), coverage(81, 60, secToNs(99.9), secToNs(104.0)), HealthConfig{});
  EXPECT_EQ(h.status, "ok");
  // Full coverage stays ok.
  h = assessHealth(straightLine(78), coverage(81, 78, secToNs(99.9), secToNs(104.0)), HealthConfig{});
  EXPECT_EQ(h.status, "ok");
  EXPECT_TRUE(h.reasons.empty());
  // Divergence keeps its verdict; the coverage reason is added.
  auto jump = straightLine(11);
  for (size_t k = 5; k < jump.size(); ++k) jump[k].T_w_b.translation().y() += 2.0;
  h = assessHealth(jump, coverage(81, 11, secToNs(103.5), secToNs(104.0)), HealthConfig{});
  EXPECT_EQ(h.status, "diverged");
}

}  // namespace
}  // namespace gvio
