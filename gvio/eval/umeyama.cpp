#include "gvio/eval/umeyama.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace gvio {

Mat4 Sim3Transform::matrix() const {
  Mat4 T = Mat4::Identity();
  T.block<3, 3>(0, 0) = scale * R;
  T.block<3, 1>(0, 3) = t;
  return T;
}

Sim3Transform umeyamaAlignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                               bool with_scale) {
  const Eigen::Index n = src.cols();
  if (n != dst.cols()) throw std::invalid_argument("umeyamaAlignment: point sets differ in size");
  if (n < 3) {
    throw std::invalid_argument("umeyamaAlignment: need at least 3 point pairs, got " +
                                std::to_string(n));
  }
  const Vec3 mu_src = src.rowwise().mean();
  const Vec3 mu_dst = dst.rowwise().mean();
  const Eigen::Matrix3Xd xs = src.colwise() - mu_src;
  const Eigen::Matrix3Xd xd = dst.colwise() - mu_dst;
  // Eq. (36) source variance and eq. (38) cross-covariance (1/n normalization).
  const double var_src = xs.squaredNorm() / static_cast<double>(n);
  const Mat3 sigma = xd * xs.transpose() / static_cast<double>(n);
  Eigen::JacobiSVD<Mat3> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Eq. (39)-(40): flip the last axis when U V^T would be a reflection.
  Vec3 s = Vec3::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;
  Sim3Transform T;
  T.R = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  if (with_scale) {
    if (var_src <= 1e-300)
      throw std::invalid_argument("umeyamaAlignment: source points have no spread");
    T.scale = svd.singularValues().dot(s) / var_src;  // eq. (42)
    // A scale that shrinks the source to (nearly) a point "fits" any target by its mean (the
    // aligned source explains under 1% of the target's variance, (0.1)^2): the
    // source does not follow the target's motion (e.g. a near-static estimate against a
    // moving ground truth gives scale ~0 and a meaningless ATE). Refuse it.
    const double spread_src = std::sqrt(var_src), spread_dst = std::sqrt(xd.squaredNorm() / n);
    if (!(T.scale * spread_src > 0.1 * spread_dst)) {
      char buf[400];
      std::snprintf(buf, sizeof(buf),
                    "umeyamaAlignment: degenerate sim3 alignment: scale %.3g maps the source's "
                    "%.3g m spread onto %.3g m against the target's %.3g m (the source does not "
                    "follow the target's motion)",
                    T.scale, spread_src, T.scale * spread_src, spread_dst);
      throw std::invalid_argument(buf);
    }
  }
  T.t = mu_dst - T.scale * T.R * mu_src;  // eq. (41)
  return T;
}

}  // namespace gvio
