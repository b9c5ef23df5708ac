// GCC 12 reports a false -Warray-bounds inside Eigen::umeyama (AVX loads of a 3-vector),
// located in GCC's own avxintrin.h, so it is silenced for this file, before any include.
#pragma GCC diagnostic ignored "-Warray-bounds"
#include "gvio/core/umeyama.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace gvio {
namespace {

Eigen::Matrix3Xd randomPoints(int n, std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, 2.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Vec3(g(*rng), g(*rng), g(*rng));
  return p;
}

Mat3 randomRotation(std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return Quat(g(*rng), g(*rng), g(*rng), g(*rng)).normalized().toRotationMatrix();
}

TEST(Umeyama, RecoversAKnownSim3Exactly) {
  std::mt19937 rng(1);
  const Eigen::Matrix3Xd src = randomPoints(50, &rng);
  const Mat3 R = randomRotation(&rng);
  const Vec3 t(1.0, -2.0, 3.5);
  const double s = 2.7;
  const Eigen::Matrix3Xd dst = ((s * R * src).colwise() + t).eval();
  const Sim3Transform T = umeyamaAlignment(src, dst, true);
  EXPECT_NEAR(T.scale, s, 1e-12);
  EXPECT_LT((T.R - R).norm(), 1e-12);
  EXPECT_LT((T.t - t).norm(), 1e-11);
  EXPECT_NEAR(T.R.determinant(), 1.0, 1e-12);
  for (int i = 0; i < src.cols(); ++i)
    EXPECT_LT((T.apply(Vec3(src.col(i))) - dst.col(i)).norm(), 1e-11);
}

TEST(Umeyama, WithoutScaleRecoversSe3) {
  std::mt19937 rng(2);
  const Eigen::Matrix3Xd src = randomPoints(10, &rng);
  const Mat3 R = randomRotation(&rng);
  const Vec3 t(-0.3, 0.2, 0.1);
  const Eigen::Matrix3Xd dst = ((R * src).colwise() + t).eval();
  const Sim3Transform T = umeyamaAlignment(src, dst, false);
  EXPECT_EQ(T.scale, 1.0);
  EXPECT_LT((T.R - R).norm(), 1e-12);
  EXPECT_LT((T.t - t).norm(), 1e-12);
}

TEST(Umeyama, AgreesWithEigensImplementationOnNoisyData) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  const Eigen::Matrix3Xd src = randomPoints(200, &rng);
  const Mat3 R = randomRotation(&rng);
  Eigen::Matrix3Xd dst = ((0.8 * R * src).colwise() + Vec3(4, 5, 6)).eval();
  for (int i = 0; i < dst.cols(); ++i) dst.col(i) += Vec3(noise(rng), noise(rng), noise(rng));
  for (bool with_scale : {true, false}) {
    const Sim3Transform T = umeyamaAlignment(src, dst, with_scale);
    // Eigen's own umeyama is the reference (GCC 12's -Warray-bounds in it: see the top).
    const Mat4 E = Eigen::umeyama(src, dst, with_scale);
    EXPECT_LT((T.matrix() - E).norm(), 1e-10) << with_scale;
  }
}

TEST(Umeyama, MirroredPointsStillGiveARotation) {
  std::mt19937 rng(4);
  const Eigen::Matrix3Xd src = randomPoints(30, &rng);
  Eigen::Matrix3Xd dst = src;
  dst.row(2) *= -1.0;  // a reflection: no rotation maps src onto dst
  const Sim3Transform T = umeyamaAlignment(src, dst, true);
  EXPECT_NEAR(T.R.determinant(), 1.0, 1e-12);
  EXPECT_GT(T.scale, 0.0);
}

TEST(Umeyama, RejectsTooFewOrDegeneratePoints) {
  const Eigen::Matrix3Xd two = Eigen::Matrix3Xd::Random(3, 2);
  EXPECT_THROW(umeyamaAlignment(two, two, false), std::invalid_argument);
  const Eigen::Matrix3Xd same = Eigen::Matrix3Xd::Ones(3, 5);
  EXPECT_THROW(umeyamaAlignment(same, same, true), std::invalid_argument);
  EXPECT_THROW(
      umeyamaAlignment(Eigen::Matrix3Xd::Random(3, 4), Eigen::Matrix3Xd::Random(3, 5), false),
      std::invalid_argument);
}

}  // namespace
}  // namespace gvio
