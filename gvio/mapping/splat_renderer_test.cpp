#include "gvio/mapping/splat_renderer.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "gvio/core/calibration.hpp"
#include "gvio/mapping/image_metrics.hpp"

namespace gvio {
namespace {

PinholeRadtan smallPinhole() { return PinholeRadtan(80, 60, {60.0, 55.0, 39.5, 29.5}, {}); }

Gaussian gaussianAt(const Vec3& mean, const Vec3& scale, const Quat& q, double intensity,
                    double opacity) {
  Gaussian g;
  g.mean = mean;
  g.scale = scale;
  g.rotation = q;
  const float dc = shDcFromIntensity(intensity);
  g.f_dc = {dc, dc, dc};
  g.opacity = opacity;
  return g;
}

TEST(SplatRenderer, SingleGaussianRendersToItsAnalyticFootprint) {
  const PinholeRadtan cam = smallPinhole();
  MappingConfig cfg;
  cfg.min_alpha = 1e-7;  // no truncation: compare the whole footprint
  cfg.background = 0.0;
  const SE3 T_w_c(so3::expQuat(Vec3(0.1, -0.2, 0.05)), Vec3(0.3, -0.1, 0.2));
  const Vec3 p_c(0.05, -0.03, 2.0);
  const Gaussian g =
      gaussianAt(T_w_c * p_c, Vec3(0.05, 0.15, 0.1), so3::expQuat(Vec3(0.4, 0.3, -0.6)), 0.8, 0.7);
  const RenderResult r = SplatRenderer(cfg).render({g}, cam, T_w_c);
  ASSERT_EQ(r.splats, 1);
  // EWA: Sigma_2d = J R_c_w Sigma R_c_w^T J^T + dilation I, evaluated at the pixel centres.
  Vec2 mu;
  Mat23 J;
  ASSERT_TRUE(cam.project(p_c, &mu, &J));
  const Mat3 R_c_w = T_w_c.rotation().transpose();
  Mat2 S = J * R_c_w * g.covariance() * R_c_w.transpose() * J.transpose();
  S.diagonal().array() += cfg.dilation_px2;
  const Mat2 Si = S.inverse();
  double max_err = 0.0, mass = 0.0, expected_mass = 0.0;
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const Vec2 d = Vec2(x, y) - mu;
      const double alpha = std::min(0.99, 0.7 * std::exp(-0.5 * d.dot(Si * d)));
      max_err = std::max(max_err, std::abs(r.image.at<float>(y, x) - 0.8 * alpha));
      EXPECT_NEAR(r.alpha.at<float>(y, x), alpha, 1e-4);
      mass += r.image.at<float>(y, x);
      expected_mass += 0.8 * alpha;
    }
  EXPECT_LT(max_err, 1e-4);
  EXPECT_NEAR(mass, expected_mass, 1e-3 * expected_mass);
  // Not a degenerate test: the footprint spans many pixels and is anisotropic.
  EXPECT_GT(expected_mass, 20.0);
  EXPECT_GT(std::abs(Si(0, 1)), 1e-3);
}

TEST(SplatRenderer, CompositesFrontToBackWhateverTheInputOrder) {
  const PinholeRadtan cam = smallPinhole();
  MappingConfig cfg;
  const Gaussian near =
      gaussianAt(Vec3(0, 0, 1.0), Vec3::Constant(0.05), Quat::Identity(), 1.0, 0.99);
  const Gaussian far =
      gaussianAt(Vec3(0, 0, 3.0), Vec3::Constant(0.5), Quat::Identity(), 0.5, 0.99);
  for (const auto& list : {std::vector<Gaussian>{near, far}, std::vector<Gaussian>{far, near}}) {
    const RenderResult r = SplatRenderer(cfg).render(list, cam, SE3());
    // Centre: the white near splat (alpha ~0.96) hides the gray far one; in the wrong order
    // the pixel would be ~0.5.
    EXPECT_GT(r.image.at<float>(29, 39), 0.95f);
    EXPECT_GT(r.alpha.at<float>(29, 39), 0.99f);
    // 15 px to the right only the far splat remains (sigma 10 px there, the near one 3 px).
    const double sx = 0.5 * 60.0 / 3.0, dx = 54 - 39.5, dy = 29 - 29.5;
    const double s2 = sx * sx + cfg.dilation_px2, sy2 = 0.5 * 55.0 / 3.0 * 0.5 * 55.0 / 3.0 + 0.3;
    const double a_far = 0.99 * std::exp(-0.5 * (dx * dx / s2 + dy * dy / sy2));
    EXPECT_NEAR(r.image.at<float>(29, 54), 0.5 * a_far, 2e-3);
  }
}

TEST(SplatRenderer, CentreFollowsTheDistortedProjection) {
  const RigCalibration rig = eurocRig();
  const CameraModel& cam = rig.stereo.camera(0);
  MappingConfig cfg;
  cfg.render_threads = 2;
  const Vec3 p_c(-1.2, 0.8, 2.0);  // near the corner: radial distortion moves it by pixels
  const RenderResult r = SplatRenderer(cfg).render(
      {gaussianAt(p_c, Vec3::Constant(0.003), Quat::Identity(), 1.0, 0.9)}, cam, SE3());
  Vec2 uv;
  ASSERT_TRUE(cam.project(p_c, &uv));
  cv::Point peak;
  cv::minMaxLoc(r.image, nullptr, nullptr, nullptr, &peak);
  EXPECT_LE(std::abs(peak.x - uv.x()), 0.5 + 1e-9);
  EXPECT_LE(std::abs(peak.y - uv.y()), 0.5 + 1e-9);
  // Behind the camera, nearer than the near plane, or far outside the frustum: nothing.
  for (const Vec3& p : {Vec3(0, 0, 0.1), Vec3(3.0, 0, 1.0)})
    EXPECT_EQ(
        SplatRenderer(cfg)
            .render({gaussianAt(p, Vec3::Constant(0.1), Quat::Identity(), 1.0, 0.9)}, cam, SE3())
            .splats,
        0);
  EXPECT_EQ(
      SplatRenderer(cfg)
          .render({gaussianAt(Vec3(0, 0, -2), Vec3::Constant(0.1), Quat::Identity(), 1.0, 0.9)},
                  cam, SE3())
          .splats,
      0);
}

TEST(ImageMetrics, PsnrAndSsimOnKnownCases) {
  cv::Mat a(60, 80, CV_32FC1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.2f, 0.8f);
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x) a.at<float>(y, x) = u(rng);
  cv::GaussianBlur(a, a, cv::Size(5, 5), 1.0);
  EXPECT_NEAR(psnr(a, a + 0.1), 20.0, 1e-4);  // MSE = 0.01
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-9);
  EXPECT_GT(psnr(a, a), 98.0);
  cv::Mat noisy = a.clone();
  cv::Mat n(a.size(), CV_32FC1);
  cv::randn(n, 0.0, 0.05);
  noisy += n;
  const double s = ssim(a, noisy);
  EXPECT_LT(s, 0.95);
  EXPECT_GT(s, 0.2);
  // SSIM ignores what PSNR punishes least: a constant offset still keeps the structure.
  EXPECT_GT(ssim(a, a + 0.1), s);
  cv::Mat a8;
  a.convertTo(a8, CV_8U, 255.0);
  EXPECT_GT(psnr(a, a8), 50.0);  // 8-bit quantisation only
}

}  // namespace
}  // namespace gvio
