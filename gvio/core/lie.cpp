#include "gvio/core/lie.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace gvio {
namespace so3 {

Mat3 hat(const Vec3& w) {
  Mat3 W;
  W << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return W;
}

Vec3 vee(const Mat3& W) {
  return Vec3(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
}

Mat3 exp(const Vec3& w) {
  const double theta2 = w.squaredNorm();
  const Mat3 W = hat(w);
  if (theta2 < 1e-16) return Mat3::Identity() + W + 0.5 * W * W;
  const double theta = std::sqrt(theta2);
  return Mat3::Identity() + (std::sin(theta) / theta) * W +
         ((1.0 - std::cos(theta)) / theta2) * W * W;
}

Quat expQuat(const Vec3& w) {
  const double theta2 = w.squaredNorm();
  if (theta2 < 1e-16) {
    // Second-order: q = (1 - theta^2/8, w/2 (1 - theta^2/24)).
    Quat q(1.0 - theta2 / 8.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z());
    return q.normalized();
  }
  const double theta = std::sqrt(theta2);
  const double s = std::sin(0.5 * theta) / theta;
  return Quat(std::cos(0.5 * theta), s * w.x(), s * w.y(), s * w.z());
}

Vec3 log(const Quat& q_in) {
  // Work with w >= 0 so the angle lies in [0, pi]; atan2 is accurate at both ends.
  Quat q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double sin_half = v.norm();
  if (sin_half < 1e-10) {
    // theta ~= 2 sin(theta/2); first order in v is exact to O(theta^3).
    return 2.0 * v / q.w();
  }
  const double theta = 2.0 * std::atan2(sin_half, q.w());
  return (theta / sin_half) * v;
}

Vec3 log(const Mat3& R) { return log(Quat(R)); }

Mat3 rightJacobian(const Vec3& w) {
  const double theta2 = w.squaredNorm();
  const Mat3 W = hat(w);
  if (theta2 < 1e-10) return Mat3::Identity() - 0.5 * W + (1.0 / 6.0) * W * W;
  const double theta = std::sqrt(theta2);
  return Mat3::Identity() - ((1.0 - std::cos(theta)) / theta2) * W +
         ((theta - std::sin(theta)) / (theta2 * theta)) * W * W;
}

Mat3 leftJacobian(const Vec3& w) { return rightJacobian(-w); }

Mat3 rightJacobianInv(const Vec3& w) {
  const double theta2 = w.squaredNorm();
  const Mat3 W = hat(w);
  if (theta2 < 1e-10) return Mat3::Identity() + 0.5 * W + (1.0 / 12.0) * W * W;
  const double theta = std::sqrt(theta2);
  // Singular at theta = 2 pi (outside log's range); fine on [0, pi].
  const double coef = 1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Mat3::Identity() + 0.5 * W + coef * W * W;
}

Mat3 normalize(const Mat3& R) {
  Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 out = svd.matrixU() * svd.matrixV().transpose();
  if (out.determinant() < 0) {
    Mat3 U = svd.matrixU();
    U.col(2) *= -1.0;
    out = U * svd.matrixV().transpose();
  }
  return out;
}

}  // namespace so3

SE3 SE3::exp(const Vec6& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  return SE3(so3::expQuat(phi), so3::leftJacobian(phi) * rho);
}

Vec6 SE3::log() const {
  Vec6 xi;
  const Vec3 phi = so3::log(q_);
  xi.tail<3>() = phi;
  xi.head<3>() = so3::leftJacobian(phi).inverse() * t_;
  return xi;
}

Mat4 SE3::matrix() const {
  Mat4 T = Mat4::Identity();
  T.block<3, 3>(0, 0) = rotation();
  T.block<3, 1>(0, 3) = t_;
  return T;
}

SE3 SE3::inverse() const {
  const Quat qi = q_.conjugate();
  return SE3(qi, -(qi * t_));
}

}  // namespace gvio
