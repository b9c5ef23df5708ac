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
  // The same composite as render() (to float rounding: the two code paths may contract
  // multiply-adds into FMAs differently).
  EXPECT_LT(cv::norm(rendered.image, r.render(gs, cam, T).image, cv::NORM_INF), 1e-6);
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

// dL/dmean (world) and, through covarianceGradientToScaleRotation, dL/dlog(scale) and dL/dtheta
// (R <- R exp(theta)) against central differences of the rendered MSE, on a distorted camera
// (so that the projection Jacobian's own dependence on the mean is exercised).
// The same smooth-composite setup as the appearance gradient test above (the duplicates tool
// pairs them), with a distorted camera and the geometry gradients switched on.
TEST(PhotometricRefine, GeometryGradientsMatchNumericDifferentiation) {
  const PinholeRadtan cam(80, 60, {60.0, 55.0, 39.5, 29.5}, {-0.28, 0.07, 2e-4, -3e-4});
  MappingConfig cfg;
  cfg.min_alpha = 1e-9;
  cfg.background = 0.3;
  cfg.render_threads = 2;
  const SE3 T(so3::expQuat(Vec3(0.02, -0.03, 0.01)), Vec3(0.05, 0.0, -0.1));
  const std::vector<Gaussian> gs = scene(7);
  cv::Mat target(cam.height(), cam.width(), CV_32FC1);
  cv::randu(target, 0.0, 1.0);
  const SplatRenderer r(cfg);
  SplatGradients g;
  g.geometry = true;
  r.lossAndGradients(gs, cam, T, target, &g);
  ASSERT_EQ(g.d_mean.size(), gs.size());
  ASSERT_EQ(g.d_cov.size(), gs.size());
  auto diff = [&](int i, auto&& perturb, double h) {
    auto plus = gs, minus = gs;
    perturb(&plus[i], h);
    perturb(&minus[i], -h);
    return (mse(r, plus, cam, T, target) - mse(r, minus, cam, T, target)) / (2 * h);
  };
  double max_rel = 0.0;
  for (size_t i = 0; i < gs.size(); ++i) {
    Vec3 d_l, d_t;
    covarianceGradientToScaleRotation(gs[i].scale, gs[i].rotation, g.d_cov[i], &d_l, &d_t);
    for (int k = 0; k < 3; ++k) {
      const double num_m = diff(i, [k](Gaussian* q, double h) { q->mean(k) += h; }, 1e-3);
      const double num_l = diff(i, [k](Gaussian* q, double h) { q->scale(k) *= std::exp(h); }, 1e-3);
      const double num_t = diff(
          i,
          [k](Gaussian* q, double h) { q->rotation = q->rotation * so3::expQuat(Vec3::Unit(k) * h); },
          1e-3);
      EXPECT_NEAR(g.d_mean[i](k), num_m, 5e-3 * std::abs(num_m) + 3e-7) << i << " " << k;
      EXPECT_NEAR(d_l(k), num_l, 5e-3 * std::abs(num_l) + 3e-7) << i << " " << k;
      EXPECT_NEAR(d_t(k), num_t, 5e-3 * std::abs(num_t) + 3e-7) << i << " " << k;
      if (std::abs(num_m) > 1e-4)
        max_rel = std::max(max_rel, std::abs(g.d_mean[i](k) - num_m) / std::abs(num_m));
    }
    EXPECT_GT(g.d_mean[i].norm(), 1e-5) << i;  // every Gaussian is visible
  }
  std::printf("mean gradient: max relative error %.2g (components > 1e-4)\n", max_rel);
  EXPECT_LT(max_rel, 2e-3);
  // Without the request, no geometry gradients are computed.
  SplatGradients plain;
  r.lossAndGradients(gs, cam, T, target, &plain);
  EXPECT_TRUE(plain.d_mean.empty());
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

// Means displaced from the truth by 4 cm (1.2 px) move back under the refinement of "means" (the
// appearance alone cannot), and the Mahalanobis gate holds each mean inside its prior ellipsoid.
TEST(PhotometricRefine, MeansMoveBackWithinTheirPriorAndTheGateHolds) {
  const PinholeRadtan cam = smallPinhole();
  MappingConfig cfg;
  cfg.background = 0.0;
  cfg.max_scale_m = 1.0;  // the scene's Gaussians are 5-16 cm
  const std::vector<Gaussian> truth = scene(11);
  std::vector<RefineView> views;
  for (int k = 0; k < 3; ++k) {
    RefineView v;
    v.camera = &cam;
    v.T_w_c = SE3(so3::expQuat(Vec3(0.0, 0.05 * (k - 1), 0.0)), Vec3(0.1 * (k - 1), 0.0, 0.0));
    v.image = SplatRenderer(cfg).render(truth, cam, v.T_w_c).image;
    views.push_back(v);
  }
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  std::vector<Gaussian> start = truth;
  for (Gaussian& g : start) g.mean += Vec3(n01(rng), n01(rng), 0.0).normalized() * 0.04;
  auto meanError = [&](const std::vector<Gaussian>& gs) {
    double e = 0.0;
    for (size_t i = 0; i < gs.size(); ++i) e += (gs[i].mean - truth[i].mean).norm() / gs.size();
    return e;
  };
  const std::vector<Mat3> wide(truth.size(), Mat3::Identity() * 0.04 * 0.04);  // sigma 4 cm
  cfg.photometric_iters = 300;
  std::vector<Gaussian> app = start, mov = start;
  const RefineStats sa = refinePhotometric(&app, views, cfg, &wide);
  cfg.photometric_params = "means";
  cfg.photometric_mean_space = "whitened";
  cfg.photometric_lr_mean = 0.05;  // sigma = 2 mm per step
  const RefineStats sm = refinePhotometric(&mov, views, cfg, &wide);
  std::printf("mean error %.4f m -> appearance %.4f, means %.4f (shift %.4f m, d2 %.2f); loss %.3g / %.3g\n",
              meanError(start), meanError(app), meanError(mov), sm.mean_shift_m, sm.mean_d2,
              sa.loss.back(), sm.loss.back());
  EXPECT_DOUBLE_EQ(meanError(app), meanError(start));
  EXPECT_LT(meanError(mov), 0.5 * meanError(start));
  EXPECT_LT(sm.loss.back(), 0.5 * sa.loss.back());
  EXPECT_GT(sm.mean_shift_m, 0.0);
  // Stepped in metres (2 mm per step: the same here, the prior being isotropic): also moves back.
  MappingConfig metric = cfg;
  metric.photometric_mean_space = "metric";
  metric.photometric_lr_mean = 0.002;
  std::vector<Gaussian> met = start;
  const RefineStats sme = refinePhotometric(&met, views, metric, &wide);
  std::printf("metric steps: mean error %.4f m, loss %.3g\n", meanError(met), sme.loss.back());
  EXPECT_LT(meanError(met), 0.5 * meanError(start));
  // A tight gate (|z|^2 <= 0.05: 8.9 mm at sigma 4 cm): no mean leaves it, most stop at it.
  MappingConfig gated = cfg;
  gated.photometric_mean_gate = 0.05;
  std::vector<Gaussian> held = start;
  const RefineStats st = refinePhotometric(&held, views, gated, &wide);
  for (size_t i = 0; i < held.size(); ++i)
    EXPECT_LE((held[i].mean - start[i].mean).norm(), std::sqrt(0.05) * 0.04 + 1e-9) << i;
  std::printf("gate 0.05: shift %.4f m, d2 %.3f, at gate %.2f\n", st.mean_shift_m, st.mean_d2,
              st.at_gate);
  EXPECT_GT(st.at_gate, 0.5);
  EXPECT_LE(st.mean_d2, 0.05 + 1e-9);
  gated.photometric_mean_space = "metric";
  held = start;
  const RefineStats stm = refinePhotometric(&held, views, gated, &wide);
  for (size_t i = 0; i < held.size(); ++i)
    EXPECT_LE((held[i].mean - start[i].mean).norm(), std::sqrt(0.05) * 0.04 + 1e-9) << i;
  EXPECT_GT(stm.at_gate, 0.5);
  // "all" also moves the shapes; the loss still drops.
  cfg.photometric_params = "all";
  std::vector<Gaussian> all = start;
  const RefineStats sl = refinePhotometric(&all, views, cfg, &wide);
  std::printf("all: mean error %.4f, loss %.3g\n", meanError(all), sl.loss.back());
  EXPECT_LT(sl.loss.back(), 0.5 * sa.loss.back());
  EXPECT_GT((all[0].scale - start[0].scale).norm(), 0.0);
}

TEST(PhotometricRefine, ScaledCameraMatchesAResizedImage) {
  const PinholeRadtan base(80, 60, {60.0, 55.0, 39.5, 29.5}, {-0.28, 0.07, 2e-4, -3e-4});
  const ScaledCamera cam(base, 0.5);
  EXPECT_EQ(cam.width(), 40);
  EXPECT_EQ(cam.height(), 30);
  const Vec3 p(0.3, -0.2, 2.0);
  Vec2 uv, uvb;
  Mat23 J, Jb;
  ASSERT_TRUE(cam.project(p, &uv, &J));
  ASSERT_TRUE(base.project(p, &uvb, &Jb));
  EXPECT_LT((uv - (0.5 * (uvb + Vec2(0.5, 0.5)) - Vec2(0.5, 0.5))).norm(), 1e-12);
  // Jacobian against central differences; unproject inverts project.
  for (int k = 0; k < 3; ++k) {
    Vec2 a, b;
    cam.project(p + 1e-6 * Vec3::Unit(k), &a);
    cam.project(p - 1e-6 * Vec3::Unit(k), &b);
    EXPECT_LT((J.col(k) - (a - b) / 2e-6).norm(), 1e-6);
  }
  Vec3 bearing;
  ASSERT_TRUE(cam.unproject(uv, &bearing));
  EXPECT_LT((bearing - p.normalized()).norm(), 1e-9);
  EXPECT_EQ(cam.clone()->width(), 40);
  EXPECT_THROW(ScaledCamera(base, 0.0), std::invalid_argument);
}

TEST(PhotometricRefine, BadConfigurationIsNamed) {
  auto message = [](auto&& edit) {
    MappingConfig c;
    edit(&c);
    try {
      validateMappingConfig(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message([](MappingConfig*) {}), "");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_iters = -1; }),
            "mapping.photometric_iters must be >= 0, got -1");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_image_scale = 2.0; }),
            "mapping.photometric_image_scale must be in (0, 1], got 2");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_keyframes = 0; }),
            "mapping.photometric_keyframes must be >= 1, got 0");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_lr_mean = 0.0; }),
            "mapping.photometric_lr_mean must be > 0, got 0");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_mean_gate = -1.0; }),
            "mapping.photometric_mean_gate must be >= 0 (0 = no bound), got -1");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_mean_prior = std::nan(""); }),
            "mapping.photometric_mean_prior must be >= 0, got nan");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_mean_space = "euclid"; }),
            "mapping.photometric_mean_space: expected whitened or metric, got 'euclid'");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_mean_prior_cov = "sphere"; }),
            "mapping.photometric_mean_prior_cov: expected propagated or footprint, got 'sphere'");
  EXPECT_EQ(message([](MappingConfig* c) { c->photometric_params = "colour"; }),
            "mapping.photometric_params: expected appearance, means or all, got 'colour'");
  // refinePhotometric validates too, and checks the prior's size.
  std::vector<Gaussian> gs(2);
  MappingConfig c;
  c.photometric_iters = 1;
  const PinholeRadtan cam = smallPinhole();
  const std::vector<RefineView> views = {RefineView{cv::Mat(60, 80, CV_8UC1, cv::Scalar(0)), &cam, SE3()}};
  const std::vector<Mat3> one(1, Mat3::Identity());
  EXPECT_THROW(refinePhotometric(&gs, views, c, &one), std::invalid_argument);
  c.photometric_lr_colour = -1.0;
  EXPECT_THROW(refinePhotometric(&gs, views, c), std::invalid_argument);
}

}  // namespace
}  // namespace gvio
