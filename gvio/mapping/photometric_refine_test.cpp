#include "gvio/mapping/photometric_refine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "gvio/mapping/splat_renderer.hpp"

namespace gvio {
namespace {

PinholeRadtan smallPinhole() { return PinholeRadtan(80, 60, {60.0, 55.0, 39.5, 29.5}, {}); }

// Overlapping anisotropic Gaussians at different depths in front of the camera.
std::vector<Gaussian> scene(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), p(0.0, 1.0);
  std::vector<Gaussian> gs;
  for (int i = 0; i < 8; ++i) {
    Gaussian g;
    g.mean = Vec3(0.4 * u(rng), 0.3 * u(rng), 2.0 + 0.8 * u(rng));
    g.scale = Vec3(0.08 + 0.08 * p(rng), 0.08 + 0.08 * p(rng), 0.05);
    g.rotation = so3::expQuat(Vec3(u(rng), u(rng), u(rng)));
    const float dc = shDcFromIntensity(0.1 + 0.8 * p(rng));
    g.f_dc = {dc, dc, dc};
    g.opacity = 0.2 + 0.65 * p(rng);  // below the 0.99 clamp everywhere
    gs.push_back(g);
  }
  return gs;
}

double mse(const SplatRenderer& r, const std::vector<Gaussian>& gs, const CameraModel& cam,
           const SE3& T, const cv::Mat& target) {
  const cv::Mat img = r.render(gs, cam, T).image;
  double s = 0.0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const double d = img.at<float>(y, x) - target.at<float>(y, x);
      s += d * d;
    }
  return s / img.total();
}

TEST(PhotometricRefine, GradientsMatchNumericDifferentiation) {
  const PinholeRadtan cam = smallPinhole();
  MappingConfig cfg;
  cfg.min_alpha = 1e-9;  // no skipping threshold: the composite is smooth in c and o
  cfg.background = 0.3;
  cfg.render_threads = 2;
  const SE3 T(so3::expQuat(Vec3(0.02, -0.03, 0.01)), Vec3(0.05, 0.0, -0.1));
  const std::vector<Gaussian> gs = scene(5);
  cv::Mat target(cam.height(), cam.width(), CV_32FC1);
  cv::randu(target, 0.0, 1.0);
  const SplatRenderer r(cfg);
  SplatGradients g;
  RenderResult rendered;
  const double loss = r.lossAndGradients(gs, cam, T, target, &g, &rendered);
  ASSERT_EQ(g.d_intensity.size(), gs.size());
  EXPECT_NEAR(loss, mse(r, gs, cam, T, target), 1e-9);
  EXPECT_EQ(cv::norm(rendered.image, r.render(gs, cam, T).image, cv::NORM_INF), 0.0);
  const double h = 1e-3;
  for (size_t i = 0; i < gs.size(); ++i) {
    auto plus = gs, minus = gs;
    const double c = intensityFromShDc(gs[i].f_dc[0]);
    const float dp = shDcFromIntensity(c + h), dm = shDcFromIntensity(c - h);
    plus[i].f_dc = {dp, dp, dp};
    minus[i].f_dc = {dm, dm, dm};
    const double num_c = (mse(r, plus, cam, T, target) - mse(r, minus, cam, T, target)) / (2 * h);
    plus = gs;
    minus = gs;
    plus[i].opacity += h;
    minus[i].opacity -= h;
    const double num_o = (mse(r, plus, cam, T, target) - mse(r, minus, cam, T, target)) / (2 * h);
    EXPECT_GT(std::abs(num_c) + std::abs(num_o), 1e-5) << i;  // every Gaussian is visible
    EXPECT_NEAR(g.d_intensity[i], num_c, 2e-3 * std::abs(num_c) + 2e-6) << i;
    EXPECT_NEAR(g.d_opacity[i], num_o, 2e-3 * std::abs(num_o) + 2e-6) << i;
  }
  // An 8-bit target is read as value / 255.
  cv::Mat t8;
  target.convertTo(t8, CV_8U, 255.0);
  cv::Mat t8f;
  t8.convertTo(t8f, CV_32F, 1.0 / 255.0);
  SplatGradients g8;
  EXPECT_NEAR(r.lossAndGradients(gs, cam, T, t8, &g8), mse(r, gs, cam, T, t8f), 1e-7);
}

TEST(PhotometricRefine, OpacityGradientIsZeroWhereAlphaIsClamped) {
  const PinholeRadtan cam = smallPinhole();
  MappingConfig cfg;
  Gaussian g;
  g.mean = Vec3(0, 0, 2.0);
  g.scale = Vec3::Constant(1e-3);  // footprint: the dilation only, one pixel at 0.99
  g.opacity = 0.999;
  const float dc = shDcFromIntensity(0.7);
  g.f_dc = {dc, dc, dc};
  cv::Mat target(cam.height(), cam.width(), CV_32FC1, cv::Scalar(0.0));
  SplatGradients gr;
  SplatRenderer(cfg).lossAndGradients({g}, cam, SE3(), target, &gr);
  EXPECT_GT(gr.d_intensity[0], 0.0);
  // Off-centre pixels (alpha < 0.99) still pull the opacity; compare with numeric.
  auto mk = [&](double o) {
    Gaussian q = g;
    q.opacity = o;
    return mse(SplatRenderer(cfg), {q}, cam, SE3(), target);
  };
  EXPECT_NEAR(gr.d_opacity[0], (mk(0.999 + 1e-4) - mk(0.999 - 1e-4)) / 2e-4,
              1e-3 * std::abs(gr.d_opacity[0]) + 1e-7);
}

TEST(PhotometricRefine, RecoversIntensitiesAndOpacitiesFromImages) {
  const PinholeRadtan cam = smallPinhole();
  MappingConfig cfg;
  cfg.background = 0.0;
  const std::vector<Gaussian> truth = scene(11);
  std::vector<RefineView> views;
  for (int k = 0; k < 3; ++k) {
    RefineView v;
    v.camera = &cam;
    v.T_w_c = SE3(so3::expQuat(Vec3(0.0, 0.05 * (k - 1), 0.0)), Vec3(0.1 * (k - 1), 0.0, 0.0));
    v.image = SplatRenderer(cfg).render(truth, cam, v.T_w_c).image;
    views.push_back(v);
  }
  std::vector<Gaussian> gs = truth;
  for (Gaussian& g : gs) {
    const float dc = shDcFromIntensity(0.5);
    g.f_dc = {dc, dc, dc};
    g.opacity = 0.5;
  }
  const std::vector<Gaussian> flat = gs;
  cfg.photometric_iters = 0;
  EXPECT_EQ(refinePhotometric(&gs, views, cfg).iterations, 0);
  cfg.photometric_iters = 300;
  const RefineStats st = refinePhotometric(&gs, views, cfg);
  ASSERT_EQ(st.iterations, 300);
  ASSERT_EQ(st.loss.size(), 300u);
  EXPECT_GT(st.loss.front(), 1e-4);
  EXPECT_LT(st.loss.back(), 0.01 * st.loss.front());
  EXPECT_GT(st.mean_iter_ms, 0.0);
  // Intensity and opacity of a lone splat on black are nearly interchangeable (c a matters),
  // so the check is the one that counts: a view between the training views, never seen.
  const SE3 T_novel(so3::expQuat(Vec3(0.0, 0.025, 0.0)), Vec3(0.05, 0.02, 0.0));
  const cv::Mat novel = SplatRenderer(cfg).render(truth, cam, T_novel).image;
  const double before = mse(SplatRenderer(cfg), flat, cam, T_novel, novel);
  const double after = mse(SplatRenderer(cfg), gs, cam, T_novel, novel);
  std::printf("novel-view MSE %.3g -> %.3g\n", before, after);
  EXPECT_LT(after, 0.02 * before);
}

}  // namespace
}  // namespace gvio
