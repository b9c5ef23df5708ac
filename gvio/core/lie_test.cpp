#include "gvio/core/lie.hpp"

#include <gtest/gtest.h>

#include <random>

namespace gvio {
namespace {

std::vector<Vec3> testRotationVectors() {
  std::vector<Vec3> out = {Vec3::Zero(),          Vec3(1e-12, 0, 0),       Vec3(1e-9, -2e-9, 3e-9),
                           Vec3(1e-6, 2e-6, -1e-6), Vec3(0.3, -0.2, 0.1),   Vec3(0, 0, M_PI - 1e-9),
                           Vec3(M_PI - 1e-4, 0, 0), Vec3(0, M_PI - 1e-6, 0), Vec3(1.0, 1.0, 1.0)};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    Vec3 axis(u(rng), u(rng), u(rng));
    axis.normalize();
    out.push_back(axis * (M_PI - 1e-3) * std::abs(u(rng)));
  }
  return out;
}

TEST(So3, HatVeeRoundTrip) {
  const Vec3 a(0.1, -2.0, 3.5), b(-1.0, 0.5, 2.0);
  EXPECT_LT((so3::hat(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((so3::vee(so3::hat(a)) - a).norm(), 1e-15);
}

TEST(So3, ExpLogRoundTrip) {
  for (const Vec3& w : testRotationVectors()) {
    const Mat3 R = so3::exp(w);
    EXPECT_LT((R * R.transpose() - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    const Vec3 w2 = so3::log(R);
    EXPECT_LT((w2 - w).norm(), 1e-7 + 1e-9 * w.norm()) << w.transpose();
    EXPECT_LT((so3::expQuat(w).toRotationMatrix() - R).norm(), 1e-12);
    EXPECT_LT((so3::log(so3::expQuat(w)) - w).norm(), 1e-9) << w.transpose();
  }
}

TEST(So3, LogNearPiIsAccurate) {
  // Rotation by exactly pi: the axis is recovered up to sign.
  const Vec3 axis = Vec3(1, 2, -2).normalized();
  const Mat3 R = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
  const Vec3 w = so3::log(R);
  EXPECT_NEAR(w.norm(), M_PI, 1e-9);
  EXPECT_NEAR(std::abs(w.normalized().dot(axis)), 1.0, 1e-9);
  EXPECT_LT((so3::exp(w) - R).norm(), 1e-9);
}

// Exp(w + d) ~= Exp(w) Exp(Jr(w) d), checked by central differences.
TEST(So3, RightJacobianMatchesNumeric) {
  for (const Vec3& w : testRotationVectors()) {
    if (w.norm() > M_PI - 1e-2) continue;  // log wraps beyond pi
    Mat3 J_num;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d[k] = h;
      const Vec3 plus = so3::log(so3::exp(w).transpose() * so3::exp(w + d));
      const Vec3 minus = so3::log(so3::exp(w).transpose() * so3::exp(w - d));
      J_num.col(k) = (plus - minus) / (2 * h);
    }
    EXPECT_LT((so3::rightJacobian(w) - J_num).norm(), 1e-6) << w.transpose();
    EXPECT_LT((so3::rightJacobianInv(w) * so3::rightJacobian(w) - Mat3::Identity()).norm(), 1e-9);
    EXPECT_LT((so3::leftJacobian(w) - so3::exp(w) * so3::rightJacobian(w)).norm(), 1e-9);
  }
}

// d Log(R Exp(d)) / d d at d=0 equals Jr^-1(Log R).
TEST(So3, RightJacobianInverseIsLogDerivative) {
  for (const Vec3& w : testRotationVectors()) {
    if (w.norm() > M_PI - 1e-2) continue;
    const Mat3 R = so3::exp(w);
    Mat3 J_num;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d[k] = h;
      J_num.col(k) = (so3::log(R * so3::exp(d)) - so3::log(R * so3::exp(-d))) / (2 * h);
    }
    EXPECT_LT((so3::rightJacobianInv(w) - J_num).norm(), 1e-5) << w.transpose();
  }
}

TEST(So3, NormalizeProjectsOntoRotations) {
  Mat3 R = so3::exp(Vec3(0.2, 0.3, -0.4));
  R(0, 1) += 1e-3;
  const Mat3 Rn = so3::normalize(R);
  EXPECT_LT((Rn * Rn.transpose() - Mat3::Identity()).norm(), 1e-12);
  EXPECT_NEAR(Rn.determinant(), 1.0, 1e-12);
  EXPECT_LT((Rn - R).norm(), 2e-3);
}

TEST(Se3, ComposeInverseAndAct) {
  const SE3 A(so3::expQuat(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  const SE3 B(so3::expQuat(Vec3(-0.3, 0.1, 0.5)), Vec3(-1, 0.5, 2));
  const Vec3 p(0.3, -0.7, 1.1);
  EXPECT_LT(((A * B) * p - A * (B * p)).norm(), 1e-12);
  EXPECT_LT(((A * A.inverse()).matrix() - Mat4::Identity()).norm(), 1e-12);
  EXPECT_LT(((A * B).matrix() - A.matrix() * B.matrix()).norm(), 1e-12);
  EXPECT_LT((SE3(A.matrix()).matrix() - A.matrix()).norm(), 1e-12);
}

TEST(Se3, ExpLogRoundTrip) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    Vec6 xi;
    for (int k = 0; k < 6; ++k) xi[k] = u(rng) * (k < 3 ? 3.0 : 1.5);
    const SE3 T = SE3::exp(xi);
    EXPECT_LT((T.log() - xi).norm(), 1e-9);
  }
  Vec6 tiny;
  tiny << 1e-10, 2e-10, -1e-10, 1e-11, 0, 3e-11;
  EXPECT_LT((SE3::exp(tiny).log() - tiny).norm(), 1e-18);
  // Exp of a pure translation is that translation.
  Vec6 tr = Vec6::Zero();
  tr.head<3>() = Vec3(1, 2, 3);
  EXPECT_LT((SE3::exp(tr).translation() - Vec3(1, 2, 3)).norm(), 1e-15);
}

// The SE(3) exponential agrees with the matrix exponential of the twist (series).
TEST(Se3, ExpMatchesMatrixExponential) {
  Vec6 xi;
  xi << 0.5, -0.3, 0.8, 0.4, -0.2, 0.7;
  Mat4 X = Mat4::Zero();
  X.block<3, 3>(0, 0) = so3::hat(xi.tail<3>());
  X.block<3, 1>(0, 3) = xi.head<3>();
  Mat4 E = Mat4::Identity(), term = Mat4::Identity();
  for (int k = 1; k < 30; ++k) {
    term = term * X / k;
    E += term;
  }
  EXPECT_LT((SE3::exp(xi).matrix() - E).norm(), 1e-12);
}

}  // namespace
}  // namespace gvio
