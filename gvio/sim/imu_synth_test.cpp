#include "gvio/sim/imu_synth.hpp"

#include <gtest/gtest.h>

namespace gvio::sim {
namespace {

struct NavState {
  Quat q;
  Vec3 p, v;
};

// Classical RK4 of q' = q (x) [0, w/2], v' = R a + g, p' = v over one step of 2 dt, using the
// samples at t, t + dt (midpoint) and t + 2 dt: a fine integrator, not the estimator's.
NavState rk4(const NavState& s, const ImuSample& s0, const ImuSample& s1, const ImuSample& s2,
             double h) {
  struct D {
    Eigen::Vector4d dq;
    Vec3 dv, dp;
  };
  auto f = [](const Eigen::Vector4d& qc, const Vec3& v, const ImuSample& m) {
    const Quat q(qc[0], qc[1], qc[2], qc[3]);
    const Quat qn = q.normalized();
    const Quat w(0, m.gyro.x(), m.gyro.y(), m.gyro.z());
    const Quat dq = q * w;
    D d;
    d.dq = 0.5 * Eigen::Vector4d(dq.w(), dq.x(), dq.y(), dq.z());
    d.dv = qn * m.accel + gravityWorld();
    d.dp = v;
    return d;
  };
  const Eigen::Vector4d q0(s.q.w(), s.q.x(), s.q.y(), s.q.z());
  const D k1 = f(q0, s.v, s0);
  const D k2 = f(q0 + 0.5 * h * k1.dq, s.v + 0.5 * h * k1.dv, s1);
  const D k3 = f(q0 + 0.5 * h * k2.dq, s.v + 0.5 * h * k2.dv, s1);
  const D k4 = f(q0 + h * k3.dq, s.v + h * k3.dv, s2);
  NavState o;
  const Eigen::Vector4d qn = q0 + h / 6 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
  o.q = Quat(qn[0], qn[1], qn[2], qn[3]).normalized();
  o.v = s.v + h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
  o.p = s.p + h / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
  return o;
}

SplineTrajectory testTrajectory(MotionPreset preset) {
  SplineTrajectory traj =
      makeTrajectory(preset, 21, 12.0, Aabb{Vec3(-5, -4, 0.8), Vec3(5, 4, 3.0)}, 1.0);
  traj.setOrigin(1403715273262142976LL);
  return traj;
}

TEST(SynthesizeImu, NoiseFreeImuIntegratesToTheTrajectory) {
  const SplineTrajectory traj = testTrajectory(MotionPreset::kFast);
  const TimeNs t0 = traj.origin();
  const TimeNs t1 = t0 + 10 * kNsPerSec;
  const ImuSynthResult imu = synthesizeImu(traj, t0, t1, 200.0, ImuCalibration{}, true, 1);
  ASSERT_EQ(imu.samples.size(), 2001u);
  EXPECT_EQ(imu.samples[1].t - imu.samples[0].t, 5000000);
  const KinematicState k0 = traj.at(t0);
  NavState s{k0.T_w_b.so3(), k0.T_w_b.translation(), k0.v_w};
  double max_err = 0.0, max_rot = 0.0;
  for (size_t k = 0; k + 2 < imu.samples.size(); k += 2) {
    s = rk4(s, imu.samples[k], imu.samples[k + 1], imu.samples[k + 2], 0.01);
    const KinematicState truth = traj.at(imu.samples[k + 2].t);
    max_err = std::max(max_err, (s.p - truth.T_w_b.translation()).norm());
    max_rot = std::max(max_rot, so3::log(Quat(truth.T_w_b.so3().conjugate() * s.q)).norm());
  }
  std::printf("[ measured ] 10 s fast: max position error %.3g m, rotation %.3g rad\n", max_err,
              max_rot);
  EXPECT_LT(max_err, 1e-3);
  EXPECT_LT(max_rot, 1e-5);
}

TEST(SynthesizeImu, StandstillMeasuresGravityOnly) {
  const SplineTrajectory traj = testTrajectory(MotionPreset::kMedium);
  const ImuSample s = idealImu(traj, traj.origin() + 500000000);
  EXPECT_LT(s.gyro.norm(), 1e-12);
  EXPECT_NEAR(s.accel.norm(), 9.81, 1e-12);
  // Specific force points up: body x is up for EuRoC's rig, so accel x ~ +9.8 (as in V1_01).
  EXPECT_GT(s.accel.x(), 9.5);
}

TEST(SynthesizeImu, NoiseAndBiasWalkHaveTheDiscretisedDensities) {
  const SplineTrajectory traj = testTrajectory(MotionPreset::kSlow);
  const ImuCalibration cal;
  const TimeNs t0 = traj.origin(), t1 = t0 + 11 * kNsPerSec;
  const ImuSynthResult noisy = synthesizeImu(traj, t0, t1, 200.0, cal, false, 5);
  const double dt = 0.005;
  double sg = 0, sa = 0, wg = 0, wa = 0;
  const size_t n = noisy.samples.size();
  for (size_t k = 0; k < n; ++k) {
    const ImuSample ideal = idealImu(traj, noisy.samples[k].t);
    sg += (noisy.samples[k].gyro - ideal.gyro - noisy.gyro_bias[k]).squaredNorm();
    sa += (noisy.samples[k].accel - ideal.accel - noisy.accel_bias[k]).squaredNorm();
    if (k + 1 < n) {
      wg += (noisy.gyro_bias[k + 1] - noisy.gyro_bias[k]).squaredNorm();
      wa += (noisy.accel_bias[k + 1] - noisy.accel_bias[k]).squaredNorm();
    }
  }
  sg = std::sqrt(sg / (3 * n));
  sa = std::sqrt(sa / (3 * n));
  wg = std::sqrt(wg / (3 * (n - 1)));
  wa = std::sqrt(wa / (3 * (n - 1)));
  EXPECT_NEAR(sg, cal.gyro_noise_density / std::sqrt(dt), 0.03 * sg);
  EXPECT_NEAR(sa, cal.accel_noise_density / std::sqrt(dt), 0.03 * sa);
  EXPECT_NEAR(wg, cal.gyro_random_walk * std::sqrt(dt), 0.03 * wg);
  EXPECT_NEAR(wa, cal.accel_random_walk * std::sqrt(dt), 0.03 * wa);
  EXPECT_GT(noisy.gyro_bias.front().norm(), 0.0);
  // Same seed, same numbers; noise_free is exactly the ideal measurement.
  const ImuSynthResult again = synthesizeImu(traj, t0, t1, 200.0, cal, false, 5);
  EXPECT_EQ(again.samples[777].accel, noisy.samples[777].accel);
  const ImuSynthResult clean = synthesizeImu(traj, t0, t1, 200.0, cal, true, 5);
  EXPECT_EQ(clean.samples[777].gyro, idealImu(traj, clean.samples[777].t).gyro);
  EXPECT_EQ(clean.gyro_bias[777], Vec3::Zero());
}

TEST(GroundTruthStates, CarryPoseVelocityAndBiasesAtImuTimes) {
  const SplineTrajectory traj = testTrajectory(MotionPreset::kMedium);
  const ImuSynthResult imu =
      synthesizeImu(traj, traj.origin(), traj.origin() + kNsPerSec, 200.0, {}, false, 2);
  const auto gt = groundTruthStates(traj, imu);
  ASSERT_EQ(gt.size(), imu.samples.size());
  EXPECT_EQ(gt[10].t, imu.samples[10].t);
  EXPECT_EQ(gt[10].b_a, imu.accel_bias[10]);
  EXPECT_EQ(gt[10].v_w, traj.at(gt[10].t).v_w);
}

}  // namespace
}  // namespace gvio::sim
