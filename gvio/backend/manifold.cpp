#include "gvio/backend/manifold.hpp"

namespace gvio {

SE3 poseFromParams(const double* x) {
  return SE3(Quat(x[6], x[3], x[4], x[5]), Vec3(x[0], x[1], x[2]));
}

void poseToParams(const SE3& T, double* x) {
  const Vec3& t = T.translation();
  const Quat& q = T.so3();
  x[0] = t.x();
  x[1] = t.y();
  x[2] = t.z();
  x[3] = q.x();
  x[4] = q.y();
  x[5] = q.z();
  x[6] = q.w();
}

void posePlus(const double* x, const double* d, double* x_plus_d) {
  const Quat q(x[6], x[3], x[4], x[5]);
  const Quat qn = (q * so3::expQuat(Vec3(d[3], d[4], d[5]))).normalized();
  for (int i = 0; i < 3; ++i) x_plus_d[i] = x[i] + d[i];
  x_plus_d[3] = qn.x();
  x_plus_d[4] = qn.y();
  x_plus_d[5] = qn.z();
  x_plus_d[6] = qn.w();
}

Vec6 poseMinus(const double* y, const double* x) {
  const Quat qx(x[6], x[3], x[4], x[5]);
  const Quat qy(y[6], y[3], y[4], y[5]);
  Vec6 d;
  for (int i = 0; i < 3; ++i) d[i] = y[i] - x[i];
  d.tail<3>() = so3::log(qx.conjugate() * qy);
  return d;
}

// PlusJacobian of q (x) Exp(dphi) at dphi = 0, rows (x y z w): 0.5 [w I + hat(v); -v^T].
// Its columns are orthogonal with norm 1/2, so the left inverse is 4 P^T.
Mat67 poseLiftMatrix(const double* x) {
  const Vec3 v(x[3], x[4], x[5]);
  const double w = x[6];
  Mat67 L = Mat67::Zero();
  L.block<3, 3>(0, 0).setIdentity();
  L.block<3, 3>(3, 3) = 2.0 * (w * Mat3::Identity() - so3::hat(v));
  L.block<3, 1>(3, 6) = -2.0 * v;
  return L;
}

bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  posePlus(x, delta, x_plus_delta);
  return true;
}

bool PoseManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  const Vec3 v(x[3], x[4], x[5]);
  const double w = x[6];
  J.setZero();
  J.block<3, 3>(0, 0).setIdentity();
  J.block<3, 3>(3, 3) = 0.5 * (w * Mat3::Identity() + so3::hat(v));
  J.block<1, 3>(6, 3) = -0.5 * v.transpose();
  return true;
}

bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Vec6> out(y_minus_x);
  out = poseMinus(y, x);
  return true;
}

bool PoseManifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Mat67> J(jacobian);
  J = poseLiftMatrix(x);
  return true;
}

}  // namespace gvio
