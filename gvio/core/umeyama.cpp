#include "gvio/core/umeyama.hpp"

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
  if (src.cols() != dst.cols())
    throw std::invalid_argument("umeyamaAlignment: point sets differ in size");
  std::vector<Vec3> s(static_cast<size_t>(src.cols())), d(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    s[i] = src.col(static_cast<Eigen::Index>(i));
    d[i] = dst.col(static_cast<Eigen::Index>(i));
  }
  return umeyamaAlignment(s, d, std::vector<double>(s.size(), 1.0), with_scale);
}

namespace {

// A scale that shrinks the source to (nearly) a point "fits" any target by its mean (the
// aligned source explains under 1% of the target's variance, (0.1)^2): the source does not
// follow the target's motion (e.g. a near-static estimate against a moving ground truth gives
// scale ~0 and a meaningless ATE). Refused.
void checkScale(double scale, double spread_src, double spread_dst) {
  if (scale * spread_src > 0.1 * spread_dst) return;
  char buf[400];
  std::snprintf(buf, sizeof(buf),
                "umeyamaAlignment: degenerate sim3 alignment: scale %.3g maps the source's "
                "%.3g m spread onto %.3g m against the target's %.3g m (the source does not "
                "follow the target's motion)",
                scale, spread_src, scale * spread_src, spread_dst);
  throw std::invalid_argument(buf);
}

}  // namespace

Sim3Transform umeyamaAlignment(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                               const std::vector<double>& w, bool with_scale) {
  const size_t n = src.size();
  if (n != dst.size()) throw std::invalid_argument("umeyamaAlignment: point sets differ in size");
  if (w.size() != n) throw std::invalid_argument("umeyamaAlignment: one weight per pair needed");
  if (n < 3) {
    throw std::invalid_argument("umeyamaAlignment: need at least 3 point pairs, got " +
                                std::to_string(n));
  }
  // Weighted means, eq. (34)-(35).
  double sw = 0.0;
  Vec3 mu_dst = Vec3::Zero(), mu_src = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    mu_dst += w[i] * dst[i];
    mu_src += w[i] * src[i];
    sw += w[i];
  }
  if (!(sw > 0.0)) throw std::invalid_argument("umeyamaAlignment: zero total weight");
  mu_dst /= sw;
  mu_src /= sw;
  // Eq. (38) cross-covariance (times the total weight; the rotation does not depend on it).
  Mat3 C = Mat3::Zero();
  for (size_t i = 0; i < n; ++i) C += w[i] * (dst[i] - mu_dst) * (src[i] - mu_src).transpose();
  Eigen::JacobiSVD<Mat3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Eq. (39)-(40): flip the last axis when U V^T would be a reflection.
  Mat3 D = Mat3::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1.0;
  Sim3Transform T;
  T.R = svd.matrixU() * D * svd.matrixV().transpose();
  if (with_scale) {
    // Eq. (36) source variance and eq. (42) scale, both times the total weight.
    double ss = 0.0, sd = 0.0;
    for (size_t i = 0; i < n; ++i) {
      ss += w[i] * (src[i] - mu_src).squaredNorm();
      sd += w[i] * (dst[i] - mu_dst).squaredNorm();
    }
    if (ss / sw <= 1e-300)
      throw std::invalid_argument("umeyamaAlignment: source points have no spread");
    T.scale = svd.singularValues().dot(D.diagonal()) / ss;
    checkScale(T.scale, std::sqrt(ss / sw), std::sqrt(sd / sw));
  }
  T.t = with_scale ? Vec3(mu_dst - T.scale * T.R * mu_src) : Vec3(mu_dst - T.R * mu_src);  // (41)
  return T;
}

}  // namespace gvio
