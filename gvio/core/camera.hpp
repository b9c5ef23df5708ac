#pragma once
// Camera models: project a 3D point in the camera frame to pixels (with its 2x3 Jacobian),
// unproject a pixel to a unit bearing vector. Unprojection is iterative where the model has
// no closed-form inverse and reports non-convergence instead of returning garbage.
#include <memory>
#include <string>
#include <vector>

#include "gvio/core/lie.hpp"

namespace gvio {

class CameraModel {
 public:
  virtual ~CameraModel() = default;

  // Returns false when the point cannot be projected (behind the camera, outside the model's
  // valid domain). J (optional) is d(uv)/d(p_c).
  virtual bool project(const Vec3& p_c, Vec2* uv, Mat23* J = nullptr) const = 0;
  // Unit bearing vector of pixel uv; false when the inverse does not converge.
  virtual bool unproject(const Vec2& uv, Vec3* bearing) const = 0;

  virtual std::string type() const = 0;                // "pinhole-radtan", "kannala-brandt"
  virtual std::vector<double> params() const = 0;      // intrinsics then distortion
  virtual std::unique_ptr<CameraModel> clone() const = 0;

  int width() const { return width_; }
  int height() const { return height_; }
  bool inImage(const Vec2& uv, double border = 0.0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= width_ - 1 - border &&
           uv.y() <= height_ - 1 - border;
  }

 protected:
  CameraModel(int w, int h) : width_(w), height_(h) {}
  int width_;
  int height_;
};

// Pinhole with radial-tangential (Brown-Conrady, k1 k2 p1 p2) distortion, as EuRoC's Kalibr
// calibration ("pinhole" + "radtan").
class PinholeRadtan final : public CameraModel {
 public:
  // intrinsics = fx fy cx cy; distortion = k1 k2 p1 p2 (missing trailing values are zero).
  PinholeRadtan(int w, int h, const std::vector<double>& intrinsics,
                const std::vector<double>& distortion);
  bool project(const Vec3& p_c, Vec2* uv, Mat23* J = nullptr) const override;
  bool unproject(const Vec2& uv, Vec3* bearing) const override;
  std::string type() const override { return "pinhole-radtan"; }
  std::vector<double> params() const override;
  std::unique_ptr<CameraModel> clone() const override {
    return std::make_unique<PinholeRadtan>(*this);
  }

  // Distorts normalized coordinates; D (optional) is d(distorted)/d(undistorted).
  Vec2 distort(const Vec2& xn, Mat2* D = nullptr) const;
  bool undistort(const Vec2& xd, Vec2* xn) const;
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }

 private:
  double fx_, fy_, cx_, cy_, k1_, k2_, p1_, p2_;
  // Squared normalized radius where the radial distortion stops being monotonic (its
  // derivative 1 + 3 k1 r^2 + 5 k2 r^4 reaches 0). Beyond it the model folds back onto the
  // image: such points are not projected and such inverses are rejected.
  double r2_max_ = 1e12;
};

// Kannala-Brandt / equidistant fisheye (k1..k4), as TUM-VI's Kalibr "equidistant" model.
class KannalaBrandt final : public CameraModel {
 public:
  KannalaBrandt(int w, int h, const std::vector<double>& intrinsics,
                const std::vector<double>& distortion);
  bool project(const Vec3& p_c, Vec2* uv, Mat23* J = nullptr) const override;
  bool unproject(const Vec2& uv, Vec3* bearing) const override;
  std::string type() const override { return "kannala-brandt"; }
  std::vector<double> params() const override;
  std::unique_ptr<CameraModel> clone() const override {
    return std::make_unique<KannalaBrandt>(*this);
  }

 private:
  double fx_, fy_, cx_, cy_, k_[4];
};

// Double sphere (Usenko, Demmel, Cremers, 3DV 2018; BASALT's "ds"): fx fy cx cy, xi, alpha.
// A point is projected through two unit spheres offset by xi along z, then a pinhole shifted
// by alpha/(1-alpha). Both directions are closed-form; the valid domain (z > -w2 |p| and,
// for alpha > 0.5, r^2 <= 1/(2 alpha - 1)) is checked, so a point outside it is rejected
// rather than projected onto a wrong pixel.
class DoubleSphere final : public CameraModel {
 public:
  // intrinsics = fx fy cx cy; distortion = xi alpha (alpha in (0, 1]).
  DoubleSphere(int w, int h, const std::vector<double>& intrinsics,
               const std::vector<double>& distortion);
  bool project(const Vec3& p_c, Vec2* uv, Mat23* J = nullptr) const override;
  bool unproject(const Vec2& uv, Vec3* bearing) const override;
  std::string type() const override { return "double-sphere"; }
  std::vector<double> params() const override;  // fx fy cx cy xi alpha
  std::unique_ptr<CameraModel> clone() const override {
    return std::make_unique<DoubleSphere>(*this);
  }
  double xi() const { return xi_; }
  double alpha() const { return alpha_; }

 private:
  double fx_, fy_, cx_, cy_, xi_, alpha_;
  double w2_;  // projection is valid for z > -w2 |p|
};

// Builds a model from Kalibr/EuRoC names: camera_model "pinhole" with distortion_model
// "radtan" (or "none"), or "pinhole"+"equidistant" / "kannala-brandt", or double sphere:
// Kalibr's "ds" (intrinsics in Kalibr's order xi alpha fu fv pu pv, distortion "none") or
// "double-sphere" (intrinsics fx fy cx cy, distortion xi alpha). Throws
// std::invalid_argument naming the unsupported combination.
std::unique_ptr<CameraModel> makeCamera(const std::string& camera_model,
                                        const std::string& distortion_model, int width,
                                        int height, const std::vector<double>& intrinsics,
                                        const std::vector<double>& distortion);

}  // namespace gvio
