#pragma once
// SO(3) and SE(3) on top of Eigen. Conventions: Hamilton quaternions (Eigen's), right
// perturbations R (+) d = R * Exp(d), right Jacobian Jr as in Forster et al. (TRO 2017),
// eq. (8): Exp(phi + d) ~= Exp(phi) * Exp(Jr(phi) d).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace gvio {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Quat = Eigen::Quaterniond;

namespace so3 {

// Skew-symmetric matrix: hat(a) * b == a.cross(b).
Mat3 hat(const Vec3& w);
// Inverse of hat (reads the three off-diagonal entries of the skew part).
Vec3 vee(const Mat3& W);

// Rodrigues' formula with a Taylor expansion for |w| < 1e-8.
Mat3 exp(const Vec3& w);
Quat expQuat(const Vec3& w);
// Rotation vector in [0, pi]; numerically careful both near 0 and near pi.
Vec3 log(const Mat3& R);
Vec3 log(const Quat& q);

// Right Jacobian of SO(3) and its inverse (Chirikjian; Forster et al. eq. 8-9).
Mat3 rightJacobian(const Vec3& w);
Mat3 rightJacobianInv(const Vec3& w);
Mat3 leftJacobian(const Vec3& w);

// Projects a nearly orthogonal matrix back onto SO(3) (SVD).
Mat3 normalize(const Mat3& R);

}  // namespace so3

// A rigid transform T_a_b: maps points from frame b to frame a, p_a = T_a_b * p_b.
class SE3 {
 public:
  SE3() : q_(Quat::Identity()), t_(Vec3::Zero()) {}
  SE3(const Quat& q, const Vec3& t) : q_(q.normalized()), t_(t) {}
  SE3(const Mat3& R, const Vec3& t) : q_(Quat(R).normalized()), t_(t) {}
  explicit SE3(const Mat4& T) : SE3(Mat3(T.block<3, 3>(0, 0)), Vec3(T.block<3, 1>(0, 3))) {}

  static SE3 identity() { return SE3(); }
  // Exp of the twist xi = (rho, phi): translation part first, rotation second.
  static SE3 exp(const Vec6& xi);
  Vec6 log() const;

  const Quat& so3() const { return q_; }
  Quat& so3() { return q_; }
  Mat3 rotation() const { return q_.toRotationMatrix(); }
  const Vec3& translation() const { return t_; }
  Vec3& translation() { return t_; }
  Mat4 matrix() const;

  SE3 inverse() const;
  SE3 operator*(const SE3& o) const { return SE3(q_ * o.q_, t_ + q_ * o.t_); }
  Vec3 operator*(const Vec3& p) const { return q_ * p + t_; }

 private:
  Quat q_;
  Vec3 t_;
};

}  // namespace gvio
