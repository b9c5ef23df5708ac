#include "gvio/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace gvio::sim {
namespace {

Aabb roomBox() { return Aabb{Vec3(-4, -3, 0.8), Vec3(4, 3, 2.5)}; }

Vec3 rotDiff(const Mat3& A, const Mat3& B) { return so3::log(Mat3(A.transpose() * B)); }

// Central differences of the pose give the analytic derivatives.
TEST(SplineTrajectory, DerivativesMatchNumericDifferentiation) {
  const SplineTrajectory traj = makeTrajectory(MotionPreset::kFast, 3, 12.0, roomBox());
  const double e = 1e-5;
  double max_v = 0, max_a = 0, max_w = 0, max_dw = 0;
  for (double t = 2.05; t < 11.0; t += 0.137) {
    const KinematicState k = traj.evaluate(t);
    const KinematicState kp = traj.evaluate(t + e), km = traj.evaluate(t - e);
    const Vec3 v_num = (kp.T_w_b.translation() - km.T_w_b.translation()) / (2 * e);
    const Vec3 a_num = (kp.v_w - km.v_w) / (2 * e);
    const Vec3 w_num = rotDiff(km.T_w_b.rotation(), kp.T_w_b.rotation()) / (2 * e);
    const Vec3 dw_num = (kp.omega_b - km.omega_b) / (2 * e);
    max_v = std::max(max_v, (v_num - k.v_w).norm());
    max_a = std::max(max_a, (a_num - k.a_w).norm());
    max_w = std::max(max_w, (w_num - k.omega_b).norm());
    max_dw = std::max(max_dw, (dw_num - k.alpha_b).norm());
  }
  EXPECT_LT(max_v, 1e-7);
  EXPECT_LT(max_a, 1e-6);
  EXPECT_LT(max_w, 1e-7);
  EXPECT_LT(max_dw, 1e-6);
}

TEST(SplineTrajectory, IsC2AtKnots) {
  const SplineTrajectory traj = makeTrajectory(MotionPreset::kMedium, 5, 10.0, roomBox());
  const double h = traj.knotSpacing();
  for (int k = 1; k < 8; ++k) {
    const double tk = 2.0 + k * h;
    const KinematicState a = traj.evaluate(tk - 1e-9), b = traj.evaluate(tk + 1e-9);
    EXPECT_LT((a.v_w - b.v_w).norm(), 1e-6);
    EXPECT_LT((a.a_w - b.a_w).norm(), 1e-6);
    EXPECT_LT((a.omega_b - b.omega_b).norm(), 1e-6);
    EXPECT_LT((a.alpha_b - b.alpha_b).norm(), 1e-6);
  }
}

TEST(MakeTrajectory, StandsStillThenMovesInsideTheBox) {
  const Aabb box = roomBox();
  const SplineTrajectory traj = makeTrajectory(MotionPreset::kMedium, 11, 20.0, box, 2.0);
  const SE3 T0 = traj.pose(0.0);
  for (double t = 0.0; t <= 2.0; t += 0.1) {
    const KinematicState k = traj.evaluate(t);
    EXPECT_LT((k.T_w_b.translation() - T0.translation()).norm(), 1e-12);
    EXPECT_LT(k.v_w.norm() + k.a_w.norm() + k.omega_b.norm(), 1e-12);
  }
  EXPECT_GT(traj.evaluate(3.0).v_w.norm(), 0.05);
  EXPECT_GE(traj.endSec(), 21.0);
  for (double t = 0.0; t <= 21.0; t += 0.05) {
    EXPECT_TRUE(box.contains(traj.pose(t).translation(), -1e-9)) << "t=" << t;
  }
}

TEST(MakeTrajectory, PresetsHitTheirSpeedAndRateTargets) {
  for (MotionPreset p : {MotionPreset::kSlow, MotionPreset::kMedium, MotionPreset::kFast}) {
    const MotionTargets target = motionTargets(p);
    const SplineTrajectory traj = makeTrajectory(p, 7, 30.0, roomBox());
    const TrajectoryStats st = trajectoryStats(traj, 2.0, 30.0);
    EXPECT_NEAR(st.mean_speed, target.mean_speed, 0.1 * target.mean_speed) << toString(p);
    EXPECT_NEAR(st.max_angular_rate, target.max_angular_rate, 0.15 * target.max_angular_rate)
        << toString(p);
    // The camera looks roughly horizontally: body z (optical axis) stays within 25 deg of level.
    for (double t = 0.0; t < 30.0; t += 0.1) {
      const Vec3 z_w = traj.pose(t).rotation().col(2);
      EXPECT_LT(std::abs(z_w.z()), std::sin(25.0 * M_PI / 180.0));
    }
  }
}

TEST(MakeTrajectory, IsDeterministicInTheSeed) {
  const SplineTrajectory a = makeTrajectory(MotionPreset::kFast, 42, 8.0, roomBox());
  const SplineTrajectory b = makeTrajectory(MotionPreset::kFast, 42, 8.0, roomBox());
  const SplineTrajectory c = makeTrajectory(MotionPreset::kFast, 43, 8.0, roomBox());
  EXPECT_EQ((a.pose(6.0).translation() - b.pose(6.0).translation()).norm(), 0.0);
  EXPECT_GT((a.pose(6.0).translation() - c.pose(6.0).translation()).norm(), 1e-3);
}

TEST(DroneAttitude, CameraLooksAlongYawWithImageYDown) {
  const Mat3 R = droneAttitude(0.3, 0.0, 0.0);
  EXPECT_LT((R.col(2) - Vec3(std::cos(0.3), std::sin(0.3), 0)).norm(), 1e-12);  // body z fwd
  EXPECT_LT((R.col(0) - Vec3::UnitZ()).norm(), 1e-12);                          // body x up
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Positive pitch looks down.
  EXPECT_LT(droneAttitude(0.0, 0.2, 0.0).col(2).z(), -0.19);
}

std::vector<StampedPose> readTum(const std::string& path) {
  std::ifstream in(path);
  std::vector<StampedPose> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string ts;
    double x, y, z, qx, qy, qz, qw;
    ss >> ts >> x >> y >> z >> qx >> qy >> qz >> qw;
    StampedPose p;
    if (!parseTimeSec(ts, &p.t)) continue;
    p.T_w_b = SE3(Quat(qw, qx, qy, qz), Vec3(x, y, z));
    out.push_back(p);
  }
  return out;
}

TEST(FitTrajectory, FollowsARealEurocFlightClosely) {
  const auto poses = readTum(std::string(GVIO_SHARED_DIR) + "/fixtures/euroc-gt/V1_02_medium.txt");
  ASSERT_GT(poses.size(), 400u);
  const SplineTrajectory traj = fitTrajectory(poses, 30.0);
  EXPECT_EQ(traj.origin(), poses.front().t);
  double sq = 0, max_rot = 0;
  int n = 0;
  for (const auto& p : poses) {
    const double t = nsToSec(p.t - poses.front().t);
    if (t > 30.0) break;
    const SE3 T = traj.pose(t);
    sq += (T.translation() - p.T_w_b.translation()).squaredNorm();
    max_rot = std::max(max_rot, rotDiff(T.rotation(), p.T_w_b.rotation()).norm());
    ++n;
  }
  const double rms = std::sqrt(sq / n);
  EXPECT_LT(rms, 0.01) << "position RMS " << rms;
  EXPECT_LT(max_rot, 3.0 * M_PI / 180.0) << "max rotation error " << max_rot;
}

TEST(FitTrajectory, RejectsBadInput) {
  std::vector<StampedPose> few(3);
  EXPECT_THROW(fitTrajectory(few), std::invalid_argument);
  std::vector<StampedPose> backwards(5);
  for (int i = 0; i < 5; ++i) backwards[i].t = (i == 3 ? 1 : i + 10) * 1000000;
  EXPECT_THROW(fitTrajectory(backwards), std::invalid_argument);
}

}  // namespace
}  // namespace gvio::sim
