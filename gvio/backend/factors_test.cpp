#include "gvio/backend/factors.hpp"

#include <gtest/gtest.h>

#include <random>

#include "gvio/backend/manifold.hpp"
#include "gvio/backend/marginalization.hpp"
#include "gvio/core/calibration.hpp"

namespace gvio {
namespace {

enum class Block { kPose, kEuclidean };

// Checks every block's analytic tangent Jacobian (ambient J * PlusJacobian for poses)
// against central differences of the residual along the manifold.
void checkJacobians(const ceres::CostFunction& cost, std::vector<std::vector<double>> x,
                    const std::vector<Block>& kinds, double tol, double eps = 1e-6) {
  const int m = cost.num_residuals();
  const size_t nb = x.size();
  std::vector<double*> ptrs(nb);
  for (size_t k = 0; k < nb; ++k) ptrs[k] = x[k].data();
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(nb);
  std::vector<double*> jp(nb);
  for (size_t k = 0; k < nb; ++k) {
    J[k].resize(m, x[k].size());
    jp[k] = J[k].data();
  }
  Eigen::VectorXd r0(m);
  ASSERT_TRUE(cost.Evaluate(ptrs.data(), r0.data(), jp.data()));
  PoseManifold manifold;
  for (size_t k = 0; k < nb; ++k) {
    const bool pose = kinds[k] == Block::kPose;
    const int dof = pose ? 6 : static_cast<int>(x[k].size());
    Eigen::MatrixXd Ja = J[k];
    if (pose) {
      Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
      manifold.PlusJacobian(x[k].data(), P.data());
      Ja = J[k] * P;
    }
    Eigen::MatrixXd Jn(m, dof);
    const std::vector<double> x0 = x[k];
    for (int d = 0; d < dof; ++d) {
      Eigen::VectorXd rp(m), rm(m);
      for (int sgn : {1, -1}) {
        std::vector<double> delta(dof, 0.0);
        delta[d] = sgn * eps;
        if (pose) {
          posePlus(x0.data(), delta.data(), x[k].data());
        } else {
          x[k] = x0;
          x[k][d] += sgn * eps;
        }
        cost.Evaluate(ptrs.data(), sgn > 0 ? rp.data() : rm.data(), nullptr);
      }
      x[k] = x0;
      Jn.col(d) = (rp - rm) / (2 * eps);
    }
    const double err = (Ja - Jn).norm() / std::max(1.0, Jn.norm());
    EXPECT_LT(err, tol) << "block " << k << "\nanalytic\n" << Ja << "\nnumeric\n" << Jn;
  }
}

std::vector<double> poseVec(const SE3& T) {
  std::vector<double> v(7);
  poseToParams(T, v.data());
  return v;
}

SE3 randomPose(std::mt19937* g, double trans = 1.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec6 xi;
  for (int i = 0; i < 6; ++i) xi[i] = n(*g);
  xi.head<3>() *= trans;
  return SE3::exp(xi);
}

TEST(PoseManifold, PlusMinusAndLift) {
  std::mt19937 g(1);
  PoseManifold m;
  for (int it = 0; it < 20; ++it) {
    const auto x = poseVec(randomPose(&g));
    Vec6 d;
    for (int i = 0; i < 6; ++i) d[i] = 0.3 * std::normal_distribution<double>()(g);
    double y[7];
    m.Plus(x.data(), d.data(), y);
    Vec6 back;
    m.Minus(y, x.data(), back.data());
    EXPECT_LT((back - d).norm(), 1e-12);
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
    m.PlusJacobian(x.data(), P.data());
    EXPECT_LT((poseLiftMatrix(x.data()) * P - Mat6::Identity()).norm(), 1e-12);
    // PlusJacobian against numeric differentiation of Plus.
    for (int k = 0; k < 6; ++k) {
      double dp[6] = {0, 0, 0, 0, 0, 0}, a[7], b[7];
      dp[k] = 1e-7;
      m.Plus(x.data(), dp, a);
      dp[k] = -1e-7;
      m.Plus(x.data(), dp, b);
      for (int r = 0; r < 7; ++r) EXPECT_NEAR((a[r] - b[r]) / 2e-7, P(r, k), 1e-6);
    }
  }
}

std::shared_ptr<ImuPreintegrator> syntheticPreint() {
  auto p = std::make_shared<ImuPreintegrator>(ImuCalibration{}, Vec3(0.01, -0.02, 0.03),
                                              Vec3(0.1, -0.05, 0.02));
  for (int k = 0; k <= 40; ++k) {
    ImuSample s;
    s.t = k * 5'000'000;
    const double t = k * 0.005;
    s.gyro = Vec3(0.3 * std::sin(3 * t), 0.5, -0.2 * std::cos(2 * t));
    s.accel = Vec3(0.5 * std::cos(t), 9.81 + 0.3 * std::sin(4 * t), 0.4);
    p->add(s);
  }
  return p;
}

TEST(Factors, ImuFactorJacobians) {
  std::mt19937 g(2);
  auto preint = syntheticPreint();
  ImuFactor f(preint, Vec3(0, 0, -9.81));
  for (int it = 0; it < 5; ++it) {
    const auto pi = poseVec(randomPose(&g)), pj = poseVec(randomPose(&g));
    std::vector<double> si = {0.5, -0.2, 0.1, 0.012, -0.018, 0.035, 0.12, -0.02, 0.05};
    std::vector<double> sj = {0.4, 0.1, -0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    checkJacobians(f, {pi, si, pj, sj},
                   {Block::kPose, Block::kEuclidean, Block::kPose, Block::kEuclidean}, 1e-5);
  }
}

TEST(Factors, ImuFactorZeroAtConsistentStates) {
  auto preint = syntheticPreint();
  const Vec3 g(0, 0, -9.81);
  ImuFactor f(preint, g);
  const SE3 Ti(so3::expQuat(Vec3(0.1, 0.2, -0.3)), Vec3(1, 2, 3));
  const Vec3 vi(0.3, -0.1, 0.2);
  const double dt = preint->dt();
  const SE3 Tj(Quat(Ti.rotation() * preint->dR()),
               Ti.translation() + vi * dt + 0.5 * g * dt * dt + Ti.rotation() * preint->dp());
  const Vec3 vj = vi + g * dt + Ti.rotation() * preint->dv();
  auto pi = poseVec(Ti), pj = poseVec(Tj);
  std::vector<double> si = {vi.x(), vi.y(), vi.z(), 0.01, -0.02, 0.03, 0.1, -0.05, 0.02};
  std::vector<double> sj = {vj.x(), vj.y(), vj.z(), 0, 0, 0, 0, 0, 0};
  const double* p[4] = {pi.data(), si.data(), pj.data(), sj.data()};
  EXPECT_LT(f.rawResidual(p).norm(), 1e-9);
  si[0] += 0.01;  // a velocity error shows up
  EXPECT_GT(f.rawResidual(p).norm(), 1e-3);
}

TEST(Factors, BiasRandomWalkJacobians) {
  BiasRandomWalkFactor f(1.9e-5, 3e-3, 0.25);
  std::vector<double> a = {1, 2, 3, 0.01, 0.02, 0.03, 0.1, 0.2, 0.3};
  std::vector<double> b = {0, 0, 0, 0.011, 0.019, 0.031, 0.11, 0.19, 0.29};
  checkJacobians(f, {a, b}, {Block::kEuclidean, Block::kEuclidean}, 1e-6, 1e-7);
}

TEST(Factors, ZeroMotionFactorJacobiansAndValue) {
  std::mt19937 g(4);
  ZeroMotionFactor f(1e-3, 2e-3, 1e-2);
  for (int it = 0; it < 5; ++it) {
    const SE3 Ti = randomPose(&g);
    const SE3 Tj = Ti * SE3::exp((Vec6() << 0.01, -0.02, 0.03, 0.2, -0.1, 0.3).finished());
    std::vector<double> sj = {0.4, 0.1, -0.3, 0.01, 0.02, 0.03, 0.1, 0.2, 0.3};
    checkJacobians(f, {poseVec(Ti), poseVec(Tj), sj},
                   {Block::kPose, Block::kPose, Block::kEuclidean}, 1e-6);
  }
  // Zero at standstill (same pose, v = 0, any bias); whitened by the sigmas otherwise.
  const auto pi = poseVec(SE3(so3::expQuat(Vec3(0.1, 0.2, -0.3)), Vec3(1, 2, 3)));
  std::vector<double> sj = {0, 0, 0, 0.01, 0.02, 0.03, 0.1, 0.2, 0.3};
  const double* p[3] = {pi.data(), pi.data(), sj.data()};
  Vec9 r;
  ASSERT_TRUE(f.Evaluate(p, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
  sj[1] = 0.02;
  ASSERT_TRUE(f.Evaluate(p, r.data(), nullptr));
  EXPECT_NEAR(r[7], 2.0, 1e-12);
}

TEST(Factors, ReprojectionFactorJacobians) {
  const RigCalibration rig = eurocRig();
  const auto& st = rig.stereo;
  const SE3 T_w_h(so3::expQuat(Vec3(0.1, -0.2, 0.3)), Vec3(0.2, -0.1, 1.0));
  const SE3 T_w_t = T_w_h * SE3(so3::expQuat(Vec3(0.03, 0.05, -0.04)), Vec3(0.2, 0.1, -0.1));
  // A point 4 m in front of the host camera, slightly off-axis.
  const Vec3 f = Vec3(0.2, -0.1, 1.0).normalized();
  const double rho = 0.25;
  for (int cam = 0; cam < 2; ++cam) {
    const Vec3 p_w = T_w_h * (st.T_b_c(0) * Vec3(f / rho));
    Vec2 uv;
    ASSERT_TRUE(st.camera(cam).project((T_w_t * st.T_b_c(cam)).inverse() * p_w, &uv));
    Mat2 cov;
    cov << 0.5, 0.1, 0.1, 0.8;
    ReprojectionFactor fac(&st.camera(cam), st.T_b_c(0), st.T_b_c(cam), f, uv + Vec2(1.0, -2.0),
                           cov);
    checkJacobians(fac, {poseVec(T_w_h), poseVec(T_w_t), {rho}},
                   {Block::kPose, Block::kPose, Block::kEuclidean}, 1e-5);
    // Residual is whitened: at the true point it equals S (uv - z).
    std::vector<double> a = poseVec(T_w_h), b = poseVec(T_w_t), c = {rho};
    const double* p[3] = {a.data(), b.data(), c.data()};
    Vec2 r;
    fac.Evaluate(p, r.data(), nullptr);
    const Vec2 e(-1.0, 2.0);
    EXPECT_NEAR(r.squaredNorm(), e.dot(cov.inverse() * e), 1e-8);
  }
}

TEST(Factors, StereoReprojectionFactorJacobian) {
  const RigCalibration rig = eurocRig();
  const auto& st = rig.stereo;
  const Vec3 f = Vec3(-0.3, 0.1, 1.0).normalized();
  Vec2 uv;
  ASSERT_TRUE(st.camera(1).project(st.T_c1_c0() * Vec3(f * 3.0), &uv));
  StereoReprojectionFactor fac(&st.camera(1), st.T_c1_c0(), f, uv, Mat2::Identity() * 0.25);
  checkJacobians(fac, {{1.0 / 3.0}}, {Block::kEuclidean}, 1e-6);
  std::vector<double> rho = {1.0 / 3.0};
  const double* p[1] = {rho.data()};
  Vec2 r;
  fac.Evaluate(p, r.data(), nullptr);
  EXPECT_LT(r.norm(), 1e-9);
}

// The time-offset factors: Jacobians (the offset included) against central differences; at
// td = 0 they equal the plain factors; and they mean what they say: a camera moving at
// constant velocity whose images are stamped `td` late (t_imu = t_cam + td) is explained
// exactly, to first order, by that td and the features' true image velocities.
TEST(Factors, ReprojectionTdFactorJacobiansAndMeaning) {
  const RigCalibration rig = eurocRig();
  const auto& st = rig.stereo;
  const SE3 T_w_h(so3::expQuat(Vec3(0.1, -0.2, 0.3)), Vec3(0.2, -0.1, 1.0));
  // Body velocity (world) and angular velocity (body) of the target frame; the host (an
  // earlier frame) moved otherwise, so the offset shows in their relative pose.
  const Vec3 v_w(0.8, -0.3, 0.2), w_b(0.3, -0.5, 0.4);
  const Vec3 v_w_h(-0.4, 0.2, 0.1), w_b_h(-0.2, 0.3, -0.1);
  const SE3 T_w_t = T_w_h * SE3(so3::expQuat(Vec3(0.03, 0.05, -0.04)), Vec3(0.2, 0.1, -0.1));
  auto at = [&](const SE3& T, double dt) {  // the pose dt seconds later
    const bool host = &T == &T_w_h;
    return SE3(T.so3() * so3::expQuat((host ? w_b_h : w_b) * dt),
               T.translation() + (host ? v_w_h : v_w) * dt);
  };
  const Vec3 f = Vec3(0.2, -0.1, 1.0).normalized();
  const double rho = 0.25;
  const Vec3 p_w = T_w_h * (st.T_b_c(0) * Vec3(f / rho));
  const double td = 0.02, h = 1e-5;
  for (int cam = 0; cam < 2; ++cam) {
    // Observations taken at IMU time t + td, stamped t; velocities by central differences.
    auto proj = [&](const SE3& T_w_b, int c) {
      Vec2 uv;
      EXPECT_TRUE(st.camera(c).project((T_w_b * st.T_b_c(c)).inverse() * p_w, &uv));
      return uv;
    };
    auto bearing = [&](double dt) {
      const Vec3 q = (at(T_w_h, dt) * st.T_b_c(0)).inverse() * p_w;
      return Vec3(q.normalized());
    };
    const Vec2 z = proj(at(T_w_t, td), cam);
    const Vec2 zdot = (proj(at(T_w_t, td + h), cam) - proj(at(T_w_t, td - h), cam)) / (2 * h);
    const Vec3 fh = bearing(td);
    const Vec3 fdot = (bearing(td + h) - bearing(td - h)) / (2 * h);
    // The landmark along the observed (late) bearing: its inverse depth at time td.
    const double rho_td = 1.0 / ((at(T_w_h, td) * st.T_b_c(0)).inverse() * p_w).norm();
    Mat2 cov;
    cov << 0.5, 0.1, 0.1, 0.8;
    ReprojectionTdFactor fac(&st.camera(cam), st.T_b_c(0), st.T_b_c(cam), fh, fdot, z, zdot, cov);
    checkJacobians(fac, {poseVec(T_w_h), poseVec(T_w_t), {rho_td}, {0.013}},
                   {Block::kPose, Block::kPose, Block::kEuclidean, Block::kEuclidean}, 1e-5);
    ReprojectionTdFactor with_dtr(&st.camera(cam), st.T_b_c(0), st.T_b_c(cam), fh, fdot, z,
                                  zdot, cov, true);
    checkJacobians(with_dtr, {poseVec(T_w_h), poseVec(T_w_t), {rho_td}, {0.013}, {0.004}},
                   {Block::kPose, Block::kPose, Block::kEuclidean, Block::kEuclidean,
                    Block::kEuclidean}, 1e-5);
    // Velocities linear in the offset (quadratic corrections): exact Jacobians too.
    ReprojectionTdFactor sloped(&st.camera(cam), st.T_b_c(0), st.T_b_c(cam), fh, fdot, z, zdot,
                                cov, true, Vec3(3.0, -2.0, 1.0), Vec2(900.0, -400.0));
    checkJacobians(sloped, {poseVec(T_w_h), poseVec(T_w_t), {rho_td}, {0.013}, {0.004}},
                   {Block::kPose, Block::kPose, Block::kEuclidean, Block::kEuclidean,
                    Block::kEuclidean}, 1e-5);
    std::vector<double> a = poseVec(T_w_h), b = poseVec(T_w_t), c = {rho_td}, d = {0.0};
    const double* p[4] = {a.data(), b.data(), c.data(), d.data()};
    Vec2 r_td0, r_plain, r_true;
    fac.Evaluate(p, r_td0.data(), nullptr);
    ReprojectionFactor plain(&st.camera(cam), st.T_b_c(0), st.T_b_c(cam), fh, z, cov);
    plain.Evaluate(p, r_plain.data(), nullptr);
    EXPECT_LT((r_td0 - r_plain).norm(), 1e-12);
    d[0] = td;
    fac.Evaluate(p, r_true.data(), nullptr);
    // Without the offset the residual is several pixels; with it, second order only.
    EXPECT_GT(r_td0.norm(), 2.0) << cam;
    EXPECT_LT(r_true.norm(), 0.05 * r_td0.norm()) << cam;
  }
}

TEST(Factors, StereoReprojectionTdFactorJacobiansAndMeaning) {
  const RigCalibration rig = eurocRig();
  const auto& st = rig.stereo;
  const Vec3 f = Vec3(-0.3, 0.1, 1.0).normalized();
  const Vec3 fdot(0.4, -0.2, 0.1);
  Vec2 uv;
  ASSERT_TRUE(st.camera(1).project(st.T_c1_c0() * Vec3(f * 3.0), &uv));
  const Vec2 zdot(120.0, -40.0);
  StereoReprojectionTdFactor fac(&st.camera(1), st.T_c1_c0(), f, fdot, uv, zdot,
                                 Mat2::Identity() * 0.25, true);
  StereoReprojectionTdFactor no_dtr(&st.camera(1), st.T_c1_c0(), f, fdot, uv, zdot,
                                    Mat2::Identity() * 0.25);
  checkJacobians(no_dtr, {{1.0 / 3.0}, {0.02}}, {Block::kEuclidean, Block::kEuclidean}, 1e-6);
  StereoReprojectionTdFactor sloped(&st.camera(1), st.T_c1_c0(), f, fdot, uv, zdot,
                                    Mat2::Identity() * 0.25, true, Vec3(2.0, 1.0, -1.0),
                                    Vec2(700.0, 300.0));
  checkJacobians(sloped, {{1.0 / 3.0}, {0.02}, {0.004}},
                 {Block::kEuclidean, Block::kEuclidean, Block::kEuclidean}, 1e-6);
  checkJacobians(fac, {{1.0 / 3.0}, {0.02}, {0.004}},
                 {Block::kEuclidean, Block::kEuclidean, Block::kEuclidean}, 1e-6);
  std::vector<double> rho = {1.0 / 3.0}, td = {0.0}, dtr = {0.0};
  const double* p[3] = {rho.data(), td.data(), dtr.data()};
  Vec2 r;
  fac.Evaluate(p, r.data(), nullptr);
  EXPECT_LT(r.norm(), 1e-9);  // td = dtr = 0: the plain stereo factor
  // The trigger delay moves the right observation along its velocity: 5 ms at 120 px/s.
  dtr[0] = 0.005;
  fac.Evaluate(p, r.data(), nullptr);
  EXPECT_NEAR(r[0], 2.0 * 0.005 * 120.0, 1e-9);  // whitened: sigma 0.5 px
  ScalarPriorFactor prior(0.01, 0.005);
  checkJacobians(prior, {{0.03}}, {Block::kEuclidean}, 1e-9);
  std::vector<double> x = {0.03};
  const double* px[1] = {x.data()};
  double rp;
  prior.Evaluate(px, &rp, nullptr);
  EXPECT_NEAR(rp, 4.0, 1e-12);
}

TEST(Factors, LinearPriorFactorJacobianAndValue) {
  std::mt19937 g(5);
  const auto x0 = poseVec(randomPose(&g));
  const std::vector<double> s0 = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  Eigen::MatrixXd J = Eigen::MatrixXd::Random(15, 15);
  Eigen::VectorXd r = Eigen::VectorXd::Random(15);
  LinearPriorFactor f({7, 9}, {x0, s0}, r, J);
  // At x_bar the residual is r_m.
  const double* p0[2] = {x0.data(), s0.data()};
  Eigen::VectorXd out(15);
  f.Evaluate(p0, out.data(), nullptr);
  EXPECT_LT((out - r).norm(), 1e-12);
  std::vector<double> x1(7);
  const double d[6] = {0.1, -0.2, 0.05, 0.2, -0.1, 0.3};
  posePlus(x0.data(), d, x1.data());
  std::vector<double> s1 = s0;
  s1[4] += 0.5;
  checkJacobians(f, {x1, s1}, {Block::kPose, Block::kEuclidean}, 1e-6);
}

TEST(Marginalization, SchurComplementEqualsMarginalCovariance) {
  const int n = 12, m = 5;
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(20, n);
  const Eigen::MatrixXd H = A.transpose() * A + Eigen::MatrixXd::Identity(n, n) * 0.1;
  const Eigen::VectorXd b = Eigen::VectorXd::Random(n);
  const DensePrior p = marginalizeDense(H, b, m, 1e-12);
  ASSERT_EQ(p.dim, n - m);
  ASSERT_EQ(p.rank, n - m);
  // The prior's information equals the inverse of the marginal covariance.
  const Eigen::MatrixXd cov = H.inverse().bottomRightCorner(n - m, n - m);
  EXPECT_LT((p.J.transpose() * p.J - cov.inverse()).norm(), 1e-8 * cov.inverse().norm());
  // The minimizer of the prior equals the marginal of the full minimizer.
  const Eigen::VectorXd x_full = -H.ldlt().solve(b);
  const Eigen::VectorXd x_prior =
      -(p.J.transpose() * p.J).ldlt().solve(p.J.transpose() * p.r);
  EXPECT_LT((x_full.tail(n - m) - x_prior).norm(), 1e-8);
  EXPECT_GT(p.condition, 1.0);
}

TEST(Marginalization, RankDeficientDirectionsAreDropped) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(4, 4);
  H(0, 0) = 2.0;
  H(1, 1) = 3.0;
  H(2, 2) = 1.0;  // dimension 3 unobserved
  const DensePrior p = marginalizeDense(H, Eigen::VectorXd::Zero(4), 1, 1e-10);
  EXPECT_EQ(p.dim, 3);
  EXPECT_EQ(p.rank, 2);
}

}  // namespace
}  // namespace gvio
