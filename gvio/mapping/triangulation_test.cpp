#include "gvio/mapping/triangulation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <random>

namespace gvio {
namespace {

// The published EuRoC rig (radtan distortion): exercises the distorted Jacobians.
const StereoCalibration& rig() {
  static const RigCalibration r = eurocRig();
  return r.stereo;
}

bool projectStereo(const Vec3& p_c0, Vec2* uv_l, Vec2* uv_r) {
  return rig().camera(0).project(p_c0, uv_l) &&
         rig().camera(1).project(rig().T_c1_c0() * p_c0, uv_r);
}

TEST(Triangulation, StereoFromExactPixelsThroughDistortion) {
  const Mat2 S = Mat2::Identity();
  TriangulationLimits lim;
  for (const Vec3& p : {Vec3(0.8, -0.5, 2.5), Vec3(-1.5, 1.0, 4.0), Vec3(0.1, 0.2, 1.0)}) {
    Vec2 uv_l, uv_r;
    ASSERT_TRUE(projectStereo(p, &uv_l, &uv_r));
    StereoPoint sp;
    ASSERT_EQ(triangulateStereo(rig(), uv_l, uv_r, S, S, lim, &sp), TriangulationStatus::kOk);
    EXPECT_LT((sp.p_c0 - p).norm(), 1e-6) << p.transpose();
    EXPECT_LT((sp.cov_c0 * sp.H_c0 - Mat3::Identity()).norm(), 1e-6);
  }
}

TEST(Triangulation, InformationMatchesNumericJacobians) {
  // Eq. 12 with numerically differentiated projections (distortion and R_c1_c0 included).
  const Vec3 p(0.7, -0.4, 3.0);
  const Mat2 So = Mat2::Identity() * 0.5, Sp = (Mat2() << 2.0, 0.3, 0.3, 1.5).finished();
  Mat3 H;
  ASSERT_TRUE(stereoPointInformation(rig(), p, So, Sp, &H));
  Mat23 Jl, Jr;
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Vec3 d = Vec3::Zero();
    d(k) = h;
    Vec2 lp, lm, rp, rm;
    ASSERT_TRUE(projectStereo(p + d, &lp, &rp));
    ASSERT_TRUE(projectStereo(p - d, &lm, &rm));
    Jl.col(k) = (lp - lm) / (2 * h);
    Jr.col(k) = (rp - rm) / (2 * h);
  }
  const Mat3 Hn = Jl.transpose() * So.inverse() * Jl + Jr.transpose() * Sp.inverse() * Jr;
  EXPECT_LT((H - Hn).norm(), 1e-5 * Hn.norm());
}

TEST(Triangulation, WorldCovarianceIsRotatedInverse) {
  const Mat3 H = (Mat3() << 4, 1, 0, 1, 3, 0.5, 0, 0.5, 2).finished();
  const Mat3 R = so3::exp(Vec3(0.3, -0.7, 1.1));
  const Mat3 expected = (R * H * R.transpose()).inverse();  // eq. 13 as written
  EXPECT_LT((worldCovariance(H, R) - expected).norm(), 1e-12);
}

// Pixels perturbed with Sigma_obs (left) and Sigma_pro (right), re-triangulated: the sample
// covariance must match H^-1 of eq. 12 within 10% (Frobenius and every eigen-direction).
void monteCarloCheck(const Vec3& p, const Mat2& So, const Mat2& Sp) {
  Vec2 uv_l, uv_r;
  ASSERT_TRUE(projectStereo(p, &uv_l, &uv_r));
  TriangulationLimits lim;
  lim.refine_iters = 5;
  StereoPoint truth;
  ASSERT_EQ(triangulateStereo(rig(), uv_l, uv_r, So, Sp, lim, &truth), TriangulationStatus::kOk);
  const Mat2 Lo = So.llt().matrixL(), Lp = Sp.llt().matrixL();
  std::mt19937 rng(42);
  std::normal_distribution<double> n01;
  const int n = 20000;
  std::vector<Vec3> pts;
  Vec3 mean = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec2 el(n01(rng), n01(rng)), er(n01(rng), n01(rng));
    StereoPoint sp;
    ASSERT_EQ(triangulateStereo(rig(), uv_l + Lo * el, uv_r + Lp * er, So, Sp, lim, &sp),
              TriangulationStatus::kOk);
    pts.push_back(sp.p_c0);
    mean += sp.p_c0;
  }
  mean /= n;
  Mat3 C = Mat3::Zero();
  for (const Vec3& q : pts) C += (q - mean) * (q - mean).transpose();
  C /= (n - 1);
  const Mat3& P = truth.cov_c0;
  EXPECT_LT((C - P).norm() / P.norm(), 0.10) << "MC:\n" << C << "\npredicted:\n" << P;
  // Direction by direction (the small lateral variances too, not just the depth one).
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(P);
  for (int k = 0; k < 3; ++k) {
    const Vec3 v = eig.eigenvectors().col(k);
    const double ratio = v.dot(C * v) / v.dot(P * v);
    EXPECT_NEAR(ratio, 1.0, 0.10) << "direction " << k;
  }
}

TEST(Triangulation, CovarianceMatchesMonteCarloEqualNoise) {
  monteCarloCheck(Vec3(0.4, -0.3, 2.5), Mat2::Identity(), Mat2::Identity());
}

TEST(Triangulation, CovarianceMatchesMonteCarloInflatedRightNoise) {
  // Sigma_pro = Sigma_obs + lambda sigma_hat^2 I with lambda = 16, sigma_hat = 0.5.
  monteCarloCheck(Vec3(-0.6, 0.5, 1.8), Mat2::Identity() * 0.5, Mat2::Identity() * 4.5);
}

TEST(Triangulation, DropsIllConditionedAndOutOfRange) {
  const Mat2 S = Mat2::Identity();
  Vec2 uv_l, uv_r;
  ASSERT_TRUE(projectStereo(Vec3(0.5, 0.2, 80.0), &uv_l, &uv_r));  // disparity ~0.6 px
  TriangulationLimits lim;
  lim.max_rel_sigma = 0.2;
  StereoPoint sp;
  EXPECT_EQ(triangulateStereo(rig(), uv_l, uv_r, S, S, lim, &sp),
            TriangulationStatus::kIllConditioned);
  lim.max_depth_m = 10.0;
  EXPECT_EQ(triangulateStereo(rig(), uv_l, uv_r, S, S, lim, &sp), TriangulationStatus::kDepthRange);
  // A right pixel "beyond infinity" (mirrored about the point at infinity): diverging rays.
  const Vec3 p(0.5, 0.2, 3.0);
  ASSERT_TRUE(projectStereo(p, &uv_l, &uv_r));
  Vec2 uv_inf;
  ASSERT_TRUE(rig().camera(1).project(rig().T_c1_c0().rotation() * p, &uv_inf));
  EXPECT_EQ(triangulateStereo(rig(), uv_l, uv_inf + (uv_inf - uv_r), S, S, lim, &sp),
            TriangulationStatus::kRaysFailed);
  TriangulationCounts c;
  c.add(TriangulationStatus::kOk);
  c.add(TriangulationStatus::kIllConditioned);
  EXPECT_EQ(c.attempted, 2);
  EXPECT_EQ(c.ill_conditioned, 1);
}

}  // namespace
}  // namespace gvio
