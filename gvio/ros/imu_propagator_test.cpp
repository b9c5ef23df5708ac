// The IMU-rate odometry against an analytic motion: accelerating along x while turning
// about z, biased IMU, 200 Hz.
#include "gvio/ros/imu_propagator.hpp"

#include <gtest/gtest.h>

namespace gvio {
namespace {

constexpr double kW = 0.5;          // rad/s about z
const Vec3 kAccelW(1.0, 0.2, 0.0);  // m/s^2, world
const Vec3 kBg(0.01, -0.02, 0.005), kBa(0.1, 0.05, -0.08);

Mat3 rotationAt(double t) { return Eigen::AngleAxisd(kW * t, Vec3::UnitZ()).toRotationMatrix(); }

// Truth at t (s): starts at rest-ish with v0, at the origin, yaw 0.
const Vec3 kV0(0.3, 0.0, 0.1);
Vec3 positionAt(double t) { return kV0 * t + 0.5 * kAccelW * t * t; }
Vec3 velocityAt(double t) { return kV0 + kAccelW * t; }

ImuSample sampleAt(double t) {
  ImuSample s;
  s.t = secToNs(t);
  s.gyro = Vec3(0, 0, kW) + kBg;
  s.accel = rotationAt(t).transpose() * (kAccelW - Vec3(0, 0, -9.81)) + kBa;
  return s;
}

TEST(ImuPropagator, FollowsTheMotionBetweenFrameStates) {
  ImuPropagator prop(9.81);
  EXPECT_FALSE(prop.addImu(sampleAt(0.0)));  // no state yet
  prop.resetTo(0, SE3(rotationAt(0), positionAt(0)), velocityAt(0), kBg, kBa);
  for (int k = 1; k <= 100; ++k) ASSERT_TRUE(prop.addImu(sampleAt(k * 0.005)));
  const PropagatedState& s = prop.state();
  EXPECT_EQ(s.t, secToNs(0.5));
  EXPECT_LT((s.T_w_b.translation() - positionAt(0.5)).norm(), 2e-3);
  EXPECT_LT((s.v_w - velocityAt(0.5)).norm(), 5e-3);
  EXPECT_LT(so3::log(Quat(Mat3(s.T_w_b.rotation().transpose() * rotationAt(0.5)))).norm(), 1e-9);
  EXPECT_LT((s.omega_b - Vec3(0, 0, kW)).norm(), 1e-12);
  // Without the bias correction the same half second drifts by centimetres: the test sees it.
  ImuPropagator biased(9.81);
  biased.resetTo(0, SE3(rotationAt(0), positionAt(0)), velocityAt(0), Vec3::Zero(), Vec3::Zero());
  for (int k = 1; k <= 100; ++k) biased.addImu(sampleAt(k * 0.005));
  EXPECT_GT((biased.state().T_w_b.translation() - positionAt(0.5)).norm(), 1e-2);
}

TEST(ImuPropagator, AFrameStateReintegratesTheSamplesAfterIt) {
  ImuPropagator prop(9.81);
  for (int k = 0; k <= 100; ++k) prop.addImu(sampleAt(k * 0.005));
  // The back-end's state for t = 0.2 s comes late, after the samples up to 0.5 s.
  prop.resetTo(secToNs(0.2), SE3(rotationAt(0.2), positionAt(0.2)), velocityAt(0.2), kBg, kBa);
  EXPECT_EQ(prop.state().t, secToNs(0.5));
  EXPECT_LT((prop.state().T_w_b.translation() - positionAt(0.5)).norm(), 1e-3);
  // A stamp slightly back is ignored; a jump back (a replay) forgets the state until the
  // next frame state.
  EXPECT_FALSE(prop.addImu(sampleAt(0.4)));
  EXPECT_TRUE(prop.hasState());
  ImuPropagator replay(9.81);
  replay.addImu(sampleAt(5.0));
  replay.resetTo(secToNs(5.0), SE3(), Vec3::Zero(), kBg, kBa);
  EXPECT_TRUE(replay.addImu(sampleAt(5.005)));
  EXPECT_FALSE(replay.addImu(sampleAt(1.0)));
  EXPECT_FALSE(replay.hasState());
  EXPECT_FALSE(replay.addImu(sampleAt(1.005)));
}

}  // namespace
}  // namespace gvio
