#include "gvio/backend/preintegration.hpp"

#include <gtest/gtest.h>

#include "gvio/sim/imu_synth.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/trajectory.hpp"

namespace gvio {
namespace {

const sim::SplineTrajectory& mediumTrajectory() {
  static const sim::SplineTrajectory traj = sim::makeTrajectory(
      sim::MotionPreset::kMedium, 3, 6.0, sim::Aabb{Vec3(-2, -2, 0.8), Vec3(2, 2, 2.2)}, 0.0);
  return traj;
}

std::vector<ImuSample> idealSamples(TimeNs t0, TimeNs t1, double rate = 200.0) {
  ImuCalibration calib;
  auto res = sim::synthesizeImu(mediumTrajectory(), t0, t1, rate, calib, true, 1);
  return res.samples;
}

ImuPreintegrator integrate(const std::vector<ImuSample>& s, const Vec3& bg = Vec3::Zero(),
                           const Vec3& ba = Vec3::Zero()) {
  ImuPreintegrator p(ImuCalibration{}, bg, ba);
  for (const auto& x : s) p.add(x);
  return p;
}

TEST(Preintegration, NoiseFreeImuIntegratesToTruth) {
  const Vec3 g(0, 0, -9.81);
  for (double t0s : {1.0, 2.5, 4.0}) {
    const TimeNs t0 = secToNs(t0s), t1 = secToNs(t0s + 0.5);
    const ImuPreintegrator p = integrate(idealSamples(t0, t1));
    const auto a = mediumTrajectory().at(t0), b = mediumTrajectory().at(t1);
    const Mat3 Ri = a.T_w_b.rotation();
    const double dt = p.dt();
    EXPECT_NEAR(dt, 0.5, 1e-9);
    const Vec3 dR_err = so3::log(Mat3(p.dR().transpose() * Ri.transpose() * b.T_w_b.rotation()));
    const Vec3 dv_true = Ri.transpose() * (b.v_w - a.v_w - g * dt);
    const Vec3 dp_true = Ri.transpose() * (b.T_w_b.translation() - a.T_w_b.translation() -
                                           a.v_w * dt - 0.5 * g * dt * dt);
    EXPECT_LT(dR_err.norm(), 2e-5) << t0s;
    EXPECT_LT((p.dv() - dv_true).norm(), 5e-4) << t0s;
    EXPECT_LT((p.dp() - dp_true).norm(), 5e-5) << t0s;
  }
}

TEST(Preintegration, CovarianceMatchesMonteCarlo) {
  const TimeNs t0 = secToNs(2.0), t1 = secToNs(2.5);
  const std::vector<ImuSample> ideal = idealSamples(t0, t1);
  const ImuCalibration calib;
  const ImuPreintegrator nominal = integrate(ideal);
  const double dt = 1.0 / 200.0;
  const double sg = calib.gyro_noise_density / std::sqrt(dt);
  const double sa = calib.accel_noise_density / std::sqrt(dt);
  sim::Rng rng(42);
  const int runs = 4000;
  Mat9 C = Mat9::Zero();
  for (int r = 0; r < runs; ++r) {
    ImuPreintegrator p(calib, Vec3::Zero(), Vec3::Zero());
    for (const auto& s : ideal) {
      ImuSample n = s;
      n.gyro += sg * Vec3(rng.normal(), rng.normal(), rng.normal());
      n.accel += sa * Vec3(rng.normal(), rng.normal(), rng.normal());
      p.add(n);
    }
    Vec9 e;
    e.segment<3>(0) = so3::log(Mat3(nominal.dR().transpose() * p.dR()));
    e.segment<3>(3) = p.dv() - nominal.dv();
    e.segment<3>(6) = p.dp() - nominal.dp();
    C += e * e.transpose();
  }
  C /= runs;
  const Mat9& P = nominal.covariance();
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(C(i, i) / P(i, i), 1.0, 0.10) << "diagonal " << i;
  // Whole matrix: relative Frobenius error of the normalized covariance.
  const Eigen::Matrix<double, 9, 1> d = P.diagonal().cwiseSqrt().cwiseInverse();
  const Mat9 Pn = d.asDiagonal() * P * d.asDiagonal();
  const Mat9 Cn = d.asDiagonal() * C * d.asDiagonal();
  EXPECT_LT((Pn - Cn).norm() / Pn.norm(), 0.10);
}

TEST(Preintegration, BiasJacobiansMatchNumeric) {
  const std::vector<ImuSample> s = idealSamples(secToNs(1.0), secToNs(1.4));
  const Vec3 bg0(0.01, -0.02, 0.005), ba0(0.05, 0.02, -0.1);
  const ImuPreintegrator p = integrate(s, bg0, ba0);
  const double eps = 1e-6;
  Mat3 JRg, Jvg, Jva, Jpg, Jpa;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k) * eps;
    const ImuPreintegrator gp = integrate(s, bg0 + e, ba0), gm = integrate(s, bg0 - e, ba0);
    const ImuPreintegrator ap = integrate(s, bg0, ba0 + e), am = integrate(s, bg0, ba0 - e);
    JRg.col(k) = so3::log(Mat3(gm.dR().transpose() * gp.dR())) / (2 * eps);
    Jvg.col(k) = (gp.dv() - gm.dv()) / (2 * eps);
    Jpg.col(k) = (gp.dp() - gm.dp()) / (2 * eps);
    Jva.col(k) = (ap.dv() - am.dv()) / (2 * eps);
    Jpa.col(k) = (ap.dp() - am.dp()) / (2 * eps);
  }
  auto rel = [](const Mat3& a, const Mat3& b) { return (a - b).norm() / b.norm(); };
  EXPECT_LT(rel(p.J_R_bg(), JRg), 1e-4);
  EXPECT_LT(rel(p.J_v_bg(), Jvg), 1e-4);
  EXPECT_LT(rel(p.J_p_bg(), Jpg), 1e-4);
  EXPECT_LT(rel(p.J_v_ba(), Jva), 1e-4);
  EXPECT_LT(rel(p.J_p_ba(), Jpa), 1e-4);

  // First-order correction vs. re-integration for a small bias change.
  const Vec3 dbg(2e-3, -1e-3, 1e-3), dba(2e-2, 1e-2, -2e-2);
  const PreintegratedDelta c = p.corrected(bg0 + dbg, ba0 + dba);
  const ImuPreintegrator q = integrate(s, bg0 + dbg, ba0 + dba);
  EXPECT_LT(so3::log(Mat3(c.dR.transpose() * q.dR())).norm(), 1e-6);
  EXPECT_LT((c.dv - q.dv()).norm(), 1e-5);
  EXPECT_LT((c.dp - q.dp()).norm(), 1e-6);
  // ...and the uncorrected deltas are clearly worse (the test can fail).
  EXPECT_GT((p.dv() - q.dv()).norm(), 10 * (c.dv - q.dv()).norm());
}

TEST(Preintegration, AppendEqualsOneIntegrationAndReintegrate) {
  const std::vector<ImuSample> s = idealSamples(secToNs(1.0), secToNs(1.5));
  const Vec3 bg(0.01, 0.0, -0.01), ba(0.1, 0.0, 0.0);
  const ImuPreintegrator whole = integrate(s, bg, ba);
  std::vector<ImuSample> a(s.begin(), s.begin() + 40), b(s.begin() + 39, s.end());
  ImuPreintegrator pa = integrate(a, bg, ba);
  const ImuPreintegrator pb = integrate(b, Vec3::Zero(), Vec3::Zero());  // other bias: ignored
  pa.append(pb);
  EXPECT_NEAR(pa.dt(), whole.dt(), 1e-12);
  EXPECT_LT((pa.dp() - whole.dp()).norm(), 1e-12);
  EXPECT_LT((pa.covariance() - whole.covariance()).norm(), 1e-15 + 1e-9 * whole.covariance().norm());
  ImuPreintegrator r = integrate(s);
  r.reintegrate(bg, ba);
  EXPECT_LT((r.dv() - whole.dv()).norm(), 1e-12);
  EXPECT_LT((r.J_p_bg() - whole.J_p_bg()).norm(), 1e-12);
}

TEST(Preintegration, SamplesBetweenInterpolatesBoundaries) {
  std::vector<ImuSample> buf;
  for (int k = 0; k <= 10; ++k) {
    ImuSample s;
    s.t = k * 5'000'000;
    s.gyro = Vec3(k, 0, 0);
    buf.push_back(s);
  }
  const auto out = imuSamplesBetween(buf, 7'500'000, 22'000'000);
  ASSERT_GE(out.size(), 3u);
  EXPECT_EQ(out.front().t, 7'500'000);
  EXPECT_NEAR(out.front().gyro.x(), 1.5, 1e-12);
  EXPECT_EQ(out.back().t, 22'000'000);
  EXPECT_NEAR(out.back().gyro.x(), 4.4, 1e-12);
  EXPECT_TRUE(imuSamplesBetween(buf, 0, 60'000'000).empty());  // not covered
  ImuPreintegrator p;
  EXPECT_TRUE(p.add(buf[1]));
  EXPECT_FALSE(p.add(buf[0]));  // not after the last sample
}

}  // namespace
}  // namespace gvio
