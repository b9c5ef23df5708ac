#include "gvio/core/triangulation.hpp"

#include <Eigen/QR>

namespace gvio {

bool closestRayPoints(const SE3& T_c0_c1, const Vec3& f0, const Vec3& f1, double* s0, double* s1) {
  const Vec3 d1 = T_c0_c1.so3() * f1;
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = f0;
  A.col(1) = -d1;
  const Eigen::ColPivHouseholderQR<Eigen::Matrix<double, 3, 2>> qr(A);
  if (qr.rank() < 2) return false;
  const Eigen::Vector2d s = qr.solve(T_c0_c1.translation());
  *s0 = s[0];
  *s1 = s[1];
  return s.allFinite();
}

bool triangulateMidpoint(const SE3& T_c0_c1, const Vec3& f0, const Vec3& f1, Vec3* p_c0) {
  double s0 = 0.0, s1 = 0.0;
  if (!closestRayPoints(T_c0_c1, f0, f1, &s0, &s1)) return false;
  *p_c0 = 0.5 * (s0 * f0 + (T_c0_c1.translation() + s1 * (T_c0_c1.so3() * f1)));
  return true;
}

}  // namespace gvio
