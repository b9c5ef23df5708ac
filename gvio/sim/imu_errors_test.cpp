#include "gvio/sim/imu_errors.hpp"

#include <gtest/gtest.h>

#include "gvio/sim/imu_synth.hpp"

namespace gvio::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr TimeNs kT0 = 1403715273262142976LL;

SplineTrajectory testTrajectory(double seconds) {
  SplineTrajectory traj = makeTrajectory(MotionPreset::kFast, 21, seconds,
                                         Aabb{Vec3(-5, -4, 0.8), Vec3(5, 4, 3.0)}, 1.0);
  traj.setOrigin(kT0);
  return traj;
}

TEST(ImuErrors, LevelOneHasTheDocumentedMagnitudesAndScalesLinearly) {
  const TimeNs t1 = kT0 + 200 * kNsPerSec;
  const ImuErrors e = makeImuErrors(1.0, ImuErrorTerms{}, 3, kT0, t1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(std::abs(e.scale_g[i]), 0.01);
    EXPECT_LE(std::abs(e.scale_g[i]), 0.02);
    EXPECT_GE(std::abs(e.scale_a[i]), 0.01);
    EXPECT_LE(std::abs(e.scale_a[i]), 0.02);
    EXPECT_NEAR(e.axes_g.row(i).norm(), 1.0, 1e-15);
    EXPECT_NEAR(e.axes_a.row(i).norm(), 1.0, 1e-15);
    for (int j = 0; j < 3; ++j) {
      const double gs = std::abs(e.g_sens(i, j)) / (kDeg / 9.81);  // deg/s per g
      EXPECT_GE(gs, 0.05);
      EXPECT_LE(gs, 0.1);
      if (i == j) continue;
      // Row i = normalize(e_i + sum m_ij e_j): m_ij = M(i, j) / M(i, i).
      const double mg = std::abs(e.axes_g(i, j) / e.axes_g(i, i)) / kDeg;
      EXPECT_GE(mg, 0.5);
      EXPECT_LE(mg, 1.0);
      const double ma = std::abs(e.axes_a(i, j) / e.axes_a(i, i)) / kDeg;
      if (j > i) {
        EXPECT_EQ(e.axes_a(i, j), 0.0);  // lower-triangular: accel x defines the frame
      } else {
        EXPECT_GE(ma, 0.5);
        EXPECT_LE(ma, 1.0);
      }
    }
  }
  // Steps: the first 10-30 s after the start, then every 10-30 s, of the documented sizes.
  ASSERT_GE(e.steps.size(), 6u);
  TimeNs prev = kT0;
  for (const BiasStep& s : e.steps) {
    EXPECT_GE(s.t - prev, 10 * kNsPerSec);
    EXPECT_LE(s.t - prev, 30 * kNsPerSec);
    EXPECT_LE(s.t, t1);
    EXPECT_NEAR(s.d_gyro.norm(), 0.02, 1e-15);
    EXPECT_NEAR(s.d_accel.norm(), 0.2, 1e-15);
    prev = s.t;
  }
  EXPECT_GT(t1 - prev, 0);
  // Half the level: half of every error, the same step times.
  const ImuErrors h = makeImuErrors(0.5, ImuErrorTerms{}, 3, kT0, t1);
  EXPECT_NEAR((h.scale_g - 0.5 * e.scale_g).norm(), 0.0, 1e-15);
  EXPECT_NEAR((h.g_sens - 0.5 * e.g_sens).norm(), 0.0, 1e-15);
  EXPECT_NEAR(h.axes_g(1, 0) / h.axes_g(1, 1), 0.5 * e.axes_g(1, 0) / e.axes_g(1, 1), 1e-15);
  ASSERT_EQ(h.steps.size(), e.steps.size());
  EXPECT_EQ(h.steps[0].t, e.steps[0].t);
  EXPECT_NEAR(h.steps[0].d_gyro.norm(), 0.01, 1e-15);
  // Level 0 is the ideal sensor; terms can be switched off one by one.
  EXPECT_FALSE(makeImuErrors(0.0, ImuErrorTerms{}, 3, kT0, t1).any());
  const ImuErrors only_steps = makeImuErrors(1.0, parseImuErrorTerms("steps"), 3, kT0, t1);
  EXPECT_TRUE(only_steps.gyroMatrix().isIdentity() && only_steps.g_sens.isZero());
  EXPECT_EQ(only_steps.steps.size(), e.steps.size());
  EXPECT_THROW(parseImuErrorTerms("scale,wobble"), std::invalid_argument);
  EXPECT_THROW(makeImuErrors(1.2, ImuErrorTerms{}, 3, kT0, t1), std::invalid_argument);
}

TEST(ImuErrors, NoiseFreeMeasurementIsTheFormulaAppliedToTheTrueMotion) {
  const SplineTrajectory traj = testTrajectory(40.0);
  const TimeNs t1 = kT0 + 40 * kNsPerSec;
  const ImuErrors e = makeImuErrors(1.0, ImuErrorTerms{}, 8, kT0, t1);
  ASSERT_GE(e.steps.size(), 1u);
  ImuSynthOptions opt;
  opt.errors = &e;
  const ImuSynthResult imu = synthesizeImu(traj, kT0, t1, 200.0, ImuCalibration{}, true, 1, opt);
  const Mat3 Tg = (Mat3::Identity() + Mat3(e.scale_g.asDiagonal())) * e.axes_g;
  const Mat3 Ta = (Mat3::Identity() + Mat3(e.scale_a.asDiagonal())) * e.axes_a;
  size_t jumps = 0;
  double max_g = 0.0, max_a = 0.0;
  for (size_t k = 0; k < imu.samples.size(); ++k) {
    const TimeNs t = imu.samples[k].t;
    const KinematicState ks = traj.at(t);
    const Vec3 w = ks.omega_b, f = ks.T_w_b.so3().conjugate() * (ks.a_w - gravityWorld());
    Vec3 bg = Vec3::Zero(), ba = Vec3::Zero();
    for (const BiasStep& s : e.steps)
      if (s.t <= t) bg += s.d_gyro, ba += s.d_accel;
    max_g = std::max(max_g, (imu.samples[k].gyro - (Tg * w + e.g_sens * f + bg)).norm());
    max_a = std::max(max_a, (imu.samples[k].accel - (Ta * f + ba)).norm());
    // The ground-truth biases are the steps' sums (no walk without noise).
    ASSERT_NEAR((imu.gyro_bias[k] - bg).norm(), 0.0, 1e-15);
    ASSERT_NEAR((imu.accel_bias[k] - ba).norm(), 0.0, 1e-15);
    if (k > 0 && (imu.gyro_bias[k] - imu.gyro_bias[k - 1]).norm() > 0) {
      // A jump: exactly one step lies in (t_{k-1}, t_k], of the documented size.
      ++jumps;
      EXPECT_NEAR((imu.gyro_bias[k] - imu.gyro_bias[k - 1]).norm(), 0.02, 1e-12);
      EXPECT_NEAR((imu.accel_bias[k] - imu.accel_bias[k - 1]).norm(), 0.2, 1e-12);
      int in = 0;
      for (const BiasStep& s : e.steps) in += s.t > imu.samples[k - 1].t && s.t <= t;
      EXPECT_EQ(in, 1);
    }
  }
  EXPECT_EQ(jumps, e.steps.size());
  EXPECT_LT(max_g, 1e-12);
  EXPECT_LT(max_a, 1e-12);
  // And the errors are there: against the ideal IMU at rest the gyro reads G_g f (~0.1 deg/s).
  const ImuSample ideal = idealImu(traj, kT0);
  const double rest = (imu.samples[0].gyro - ideal.gyro).norm();
  EXPECT_NEAR(rest, (e.g_sens * ideal.accel).norm(), 1e-12);
  EXPECT_GT(rest, 0.05 * kDeg);
}

TEST(ImuErrors, LevelZeroLeavesTheNoisyImuBitIdentical) {
  const SplineTrajectory traj = testTrajectory(5.0);
  const TimeNs t1 = kT0 + 5 * kNsPerSec;
  const ImuErrors none = makeImuErrors(0.0, ImuErrorTerms{}, 8, kT0, t1);
  ImuSynthOptions opt;
  opt.errors = &none;
  const ImuSynthResult a = synthesizeImu(traj, kT0, t1, 200.0, ImuCalibration{}, false, 4);
  const ImuSynthResult b = synthesizeImu(traj, kT0, t1, 200.0, ImuCalibration{}, false, 4, opt);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (size_t k = 0; k < a.samples.size(); ++k) {
    ASSERT_EQ(a.samples[k].gyro, b.samples[k].gyro);
    ASSERT_EQ(a.samples[k].accel, b.samples[k].accel);
  }
}

}  // namespace
}  // namespace gvio::sim
