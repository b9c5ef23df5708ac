#include "gvio/core/camera.hpp"

#include <cmath>
#include <stdexcept>

namespace gvio {
namespace {
double at(const std::vector<double>& v, size_t i) { return i < v.size() ? v[i] : 0.0; }
void requireIntrinsics(const std::vector<double>& k) {
  if (k.size() != 4) throw std::invalid_argument("camera intrinsics must be fx fy cx cy");
  if (!(k[0] > 0 && k[1] > 0)) throw std::invalid_argument("camera focal lengths must be > 0");
}
constexpr double kMinDepth = 1e-6;
}  // namespace

// ---------------------------------------------------------------- pinhole + radtan

PinholeRadtan::PinholeRadtan(int w, int h, const std::vector<double>& k,
                             const std::vector<double>& d)
    : CameraModel(w, h) {
  requireIntrinsics(k);
  if (d.size() > 4) throw std::invalid_argument("radtan distortion has at most 4 coefficients");
  fx_ = k[0], fy_ = k[1], cx_ = k[2], cy_ = k[3];
  k1_ = at(d, 0), k2_ = at(d, 1), p1_ = at(d, 2), p2_ = at(d, 3);
  for (double s = 1e-3; s < 1e4; s *= 1.01) {
    if (1.0 + 3.0 * k1_ * s + 5.0 * k2_ * s * s <= 0.0) {
      r2_max_ = s / 1.01;
      break;
    }
  }
}

std::vector<double> PinholeRadtan::params() const {
  return {fx_, fy_, cx_, cy_, k1_, k2_, p1_, p2_};
}

Vec2 PinholeRadtan::distort(const Vec2& xn, Mat2* D) const {
  const double x = xn.x(), y = xn.y();
  const double x2 = x * x, y2 = y * y, xy = x * y, r2 = x2 + y2;
  const double radial = 1.0 + k1_ * r2 + k2_ * r2 * r2;
  const Vec2 out(x * radial + 2.0 * p1_ * xy + p2_ * (r2 + 2.0 * x2),
                 y * radial + p1_ * (r2 + 2.0 * y2) + 2.0 * p2_ * xy);
  if (D) {
    const double dradial = 2.0 * k1_ + 4.0 * k2_ * r2;  // d(radial)/d(r2) * 2
    (*D)(0, 0) = radial + x * dradial * x + 2.0 * p1_ * y + 6.0 * p2_ * x;
    (*D)(0, 1) = x * dradial * y + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*D)(1, 0) = y * dradial * x + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*D)(1, 1) = radial + y * dradial * y + 6.0 * p1_ * y + 2.0 * p2_ * x;
  }
  return out;
}

bool PinholeRadtan::undistort(const Vec2& xd, Vec2* xn) const {
  // Gauss-Newton on distort(x) = xd starting from xd; converges in a few steps for real
  // lenses. Checked: the final residual must be tiny, else we report failure.
  Vec2 x = xd;
  for (int it = 0; it < 30; ++it) {
    Mat2 D;
    const Vec2 r = distort(x, &D) - xd;
    if (r.squaredNorm() < 1e-24) break;
    const double det = D.determinant();
    if (std::abs(det) < 1e-12) return false;
    x -= D.inverse() * r;
    if (!x.allFinite() || x.squaredNorm() > 1e6) return false;
  }
  if ((distort(x) - xd).norm() > 1e-9 || x.squaredNorm() > r2_max_) return false;
  *xn = x;
  return true;
}

bool PinholeRadtan::project(const Vec3& p, Vec2* uv, Mat23* J) const {
  if (p.z() < kMinDepth) return false;
  const double iz = 1.0 / p.z();
  const Vec2 xn(p.x() * iz, p.y() * iz);
  if (xn.squaredNorm() > r2_max_) return false;
  Mat2 D;
  const Vec2 xd = distort(xn, J ? &D : nullptr);
  *uv = Vec2(fx_ * xd.x() + cx_, fy_ * xd.y() + cy_);
  if (J) {
    Mat23 dxn;
    dxn << iz, 0.0, -p.x() * iz * iz, 0.0, iz, -p.y() * iz * iz;
    Mat2 F = Mat2::Zero();
    F(0, 0) = fx_;
    F(1, 1) = fy_;
    *J = F * D * dxn;
  }
  return true;
}

bool PinholeRadtan::unproject(const Vec2& uv, Vec3* bearing) const {
  const Vec2 xd((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
  Vec2 xn;
  if (!undistort(xd, &xn)) return false;
  *bearing = Vec3(xn.x(), xn.y(), 1.0).normalized();
  return true;
}

// ---------------------------------------------------------------- Kannala-Brandt

KannalaBrandt::KannalaBrandt(int w, int h, const std::vector<double>& k,
                             const std::vector<double>& d)
    : CameraModel(w, h) {
  requireIntrinsics(k);
  if (d.size() > 4) throw std::invalid_argument("equidistant distortion has 4 coefficients");
  fx_ = k[0], fy_ = k[1], cx_ = k[2], cy_ = k[3];
  for (int i = 0; i < 4; ++i) k_[i] = at(d, i);
}

std::vector<double> KannalaBrandt::params() const {
  return {fx_, fy_, cx_, cy_, k_[0], k_[1], k_[2], k_[3]};
}

bool KannalaBrandt::project(const Vec3& p, Vec2* uv, Mat23* J) const {
  const double r2 = p.x() * p.x() + p.y() * p.y();
  const double r = std::sqrt(r2);
  const double theta = std::atan2(r, p.z());
  if (theta > M_PI - 1e-6) return false;  // straight behind: no defined direction
  const double t2 = theta * theta;
  const double d =
      theta * (1.0 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3]))));
  if (r < 1e-9) {
    if (p.z() < kMinDepth) return false;
    // Limit r -> 0: d/r -> 1/z (d ~ theta ~ r/z).
    *uv = Vec2(cx_ + fx_ * p.x() / p.z(), cy_ + fy_ * p.y() / p.z());
    if (J) {
      const double iz = 1.0 / p.z();
      *J << fx_ * iz, 0.0, -fx_ * p.x() * iz * iz, 0.0, fy_ * iz, -fy_ * p.y() * iz * iz;
    }
    return true;
  }
  const double s = d / r;
  *uv = Vec2(cx_ + fx_ * s * p.x(), cy_ + fy_ * s * p.y());
  if (J) {
    const double dd_dtheta =
        1.0 + t2 * (3.0 * k_[0] + t2 * (5.0 * k_[1] + t2 * (7.0 * k_[2] + t2 * 9.0 * k_[3])));
    const double n2 = r2 + p.z() * p.z();
    // dtheta/dp = (x z / (r n2), y z / (r n2), -r / n2)
    const Vec3 dtheta(p.x() * p.z() / (r * n2), p.y() * p.z() / (r * n2), -r / n2);
    const Vec3 dr(p.x() / r, p.y() / r, 0.0);
    const Vec3 ds = (dd_dtheta * dtheta * r - d * dr) / r2;  // d(d/r)/dp
    Eigen::Matrix<double, 2, 3> M;
    M.row(0) = p.x() * ds.transpose();
    M.row(1) = p.y() * ds.transpose();
    M(0, 0) += s;
    M(1, 1) += s;
    M.row(0) *= fx_;
    M.row(1) *= fy_;
    *J = M;
  }
  return true;
}

bool KannalaBrandt::unproject(const Vec2& uv, Vec3* bearing) const {
  const Vec2 m((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
  const double rd = m.norm();
  if (rd < 1e-12) {
    *bearing = Vec3(0, 0, 1);
    return true;
  }
  // Newton on d(theta) = rd.
  double theta = rd;
  for (int it = 0; it < 30; ++it) {
    const double t2 = theta * theta;
    const double f = theta * (1.0 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3])))) - rd;
    const double df =
        1.0 + t2 * (3.0 * k_[0] + t2 * (5.0 * k_[1] + t2 * (7.0 * k_[2] + t2 * 9.0 * k_[3])));
    if (std::abs(df) < 1e-12) return false;
    const double step = f / df;
    theta -= step;
    if (std::abs(step) < 1e-14) break;
  }
  const double t2 = theta * theta;
  const double res =
      theta * (1.0 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3])))) - rd;
  if (!std::isfinite(theta) || std::abs(res) > 1e-9 || theta < 0 || theta > M_PI) return false;
  const double st = std::sin(theta);
  *bearing = Vec3(st * m.x() / rd, st * m.y() / rd, std::cos(theta));
  return true;
}

// ---------------------------------------------------------------- double sphere

DoubleSphere::DoubleSphere(int w, int h, const std::vector<double>& k,
                           const std::vector<double>& d)
    : CameraModel(w, h) {
  requireIntrinsics(k);
  if (d.size() != 2) throw std::invalid_argument("double sphere needs the two values xi alpha");
  fx_ = k[0], fy_ = k[1], cx_ = k[2], cy_ = k[3];
  xi_ = d[0], alpha_ = d[1];
  if (!(alpha_ > 0.0 && alpha_ <= 1.0) || !std::isfinite(xi_))
    throw std::invalid_argument("double sphere alpha must be in (0, 1] and xi finite");
  // Paper eq. 43-45: w1 = alpha/(1-alpha) for alpha <= 0.5, else (1-alpha)/alpha.
  const double w1 = alpha_ <= 0.5 ? alpha_ / (1.0 - alpha_) : (1.0 - alpha_) / alpha_;
  w2_ = (w1 + xi_) / std::sqrt(2.0 * w1 * xi_ + xi_ * xi_ + 1.0);
}

std::vector<double> DoubleSphere::params() const { return {fx_, fy_, cx_, cy_, xi_, alpha_}; }

bool DoubleSphere::project(const Vec3& p, Vec2* uv, Mat23* J) const {
  const double x = p.x(), y = p.y(), z = p.z();
  const double r2 = x * x + y * y;
  const double d1 = std::sqrt(r2 + z * z);
  if (d1 < kMinDepth || z <= -w2_ * d1) return false;
  const double k = xi_ * d1 + z;
  const double d2 = std::sqrt(r2 + k * k);
  const double den = alpha_ * d2 + (1.0 - alpha_) * k;
  if (den < 1e-12 * d1) return false;
  const double iden = 1.0 / den;
  *uv = Vec2(fx_ * x * iden + cx_, fy_ * y * iden + cy_);
  if (J) {
    const Vec3 dk = xi_ * p / d1 + Vec3(0, 0, 1);
    const Vec3 dd2 = (Vec3(x, y, 0) + k * dk) / d2;
    const Vec3 dden = alpha_ * dd2 + (1.0 - alpha_) * dk;
    J->row(0) = -fx_ * x * iden * iden * dden.transpose();
    J->row(1) = -fy_ * y * iden * iden * dden.transpose();
    (*J)(0, 0) += fx_ * iden;
    (*J)(1, 1) += fy_ * iden;
  }
  return true;
}

bool DoubleSphere::unproject(const Vec2& uv, Vec3* bearing) const {
  const double mx = (uv.x() - cx_) / fx_, my = (uv.y() - cy_) / fy_;
  const double r2 = mx * mx + my * my;
  if (alpha_ > 0.5 && r2 > 1.0 / (2.0 * alpha_ - 1.0)) return false;
  const double s = 1.0 - (2.0 * alpha_ - 1.0) * r2;
  if (s < 0.0) return false;
  const double mz = (1.0 - alpha_ * alpha_ * r2) / (alpha_ * std::sqrt(s) + 1.0 - alpha_);
  const double q = mz * mz + (1.0 - xi_ * xi_) * r2;
  if (q < 0.0) return false;
  const double f = (mz * xi_ + std::sqrt(q)) / (mz * mz + r2);
  const Vec3 b(f * mx, f * my, f * mz - xi_);
  if (!b.allFinite() || b.norm() < 1e-9) return false;
  *bearing = b.normalized();
  // Pixels outside the model's image (the inverse lands where project() would refuse) are
  // not a valid ray of this camera.
  Vec2 back;
  return project(*bearing, &back) && (back - uv).norm() < 1e-6 * (1.0 + uv.norm());
}

std::unique_ptr<CameraModel> makeCamera(const std::string& camera_model,
                                        const std::string& distortion_model, int width,
                                        int height, const std::vector<double>& intrinsics,
                                        const std::vector<double>& distortion) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("camera resolution must be > 0");
  if (camera_model == "pinhole" &&
      (distortion_model == "radtan" || distortion_model == "radial-tangential" ||
       distortion_model == "none" || distortion_model.empty())) {
    return std::make_unique<PinholeRadtan>(width, height, intrinsics,
                                           distortion_model == "none" ? std::vector<double>{}
                                                                      : distortion);
  }
  if ((camera_model == "pinhole" && distortion_model == "equidistant") ||
      camera_model == "kannala-brandt" || camera_model == "kb4") {
    return std::make_unique<KannalaBrandt>(width, height, intrinsics, distortion);
  }
  if (camera_model == "ds") {
    // Kalibr: intrinsics [xi alpha fu fv pu pv].
    if (intrinsics.size() != 6)
      throw std::invalid_argument("Kalibr 'ds' intrinsics must be [xi, alpha, fu, fv, pu, pv]");
    return std::make_unique<DoubleSphere>(
        width, height, std::vector<double>(intrinsics.begin() + 2, intrinsics.end()),
        std::vector<double>{intrinsics[0], intrinsics[1]});
  }
  if (camera_model == "double-sphere") {
    return std::make_unique<DoubleSphere>(width, height, intrinsics, distortion);
  }
  throw std::invalid_argument("unsupported camera model '" + camera_model + "' with distortion '" +
                              distortion_model + "'");
}

}  // namespace gvio
