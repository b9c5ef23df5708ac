#include "gvio/core/camera.hpp"

#include <gtest/gtest.h>

#include "gvio/core/calibration.hpp"

namespace gvio {
namespace {

std::vector<std::unique_ptr<CameraModel>> testCameras() {
  std::vector<std::unique_ptr<CameraModel>> cams;
  const RigCalibration euroc = eurocRig();
  cams.push_back(euroc.stereo.camera(0).clone());
  cams.push_back(euroc.stereo.camera(1).clone());
  // TUM-VI cam0 (Kalibr "equidistant").
  cams.push_back(std::make_unique<KannalaBrandt>(
      512, 512, std::vector<double>{190.97847715128717, 190.9733070521226, 254.93170605935475,
                                    256.8974428996504},
      std::vector<double>{0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202,
                          0.00020293673591811182}));
  cams.push_back(std::make_unique<PinholeRadtan>(640, 480, std::vector<double>{500, 500, 320, 240},
                                                 std::vector<double>{}));
  // TUM-VI cam0 as BASALT's double-sphere calibration gives it (tumvi_512_ds_calib.json,
  // rounded): alpha > 0.5, so the unprojection domain is bounded (r^2 <= 1/(2 alpha - 1)).
  cams.push_back(std::make_unique<DoubleSphere>(512, 512,
                                                std::vector<double>{158.286, 158.274, 254.961, 256.889},
                                                std::vector<double>{-0.17213, 0.59312}));
  // A wide (about 200 degree) double sphere with alpha < 0.5 and xi > 0.
  cams.push_back(std::make_unique<DoubleSphere>(640, 480, std::vector<double>{150, 150, 320, 240},
                                                std::vector<double>{0.5, 0.3}));
  return cams;
}

// Every pixel of the image (on a 4 px lattice plus the borders) unprojects and projects back.
TEST(Camera, RoundTripOverWholeImage) {
  for (const auto& cam : testCameras()) {
    double worst = 0.0;
    int failures = 0;
    for (int v = 0; v < cam->height(); v += 4) {
      for (int u = 0; u < cam->width(); u += 4) {
        for (const Vec2& uv : {Vec2(u, v), Vec2(cam->width() - 1, v), Vec2(u, cam->height() - 1)}) {
          Vec3 f;
          if (!cam->unproject(uv, &f)) {
            ++failures;
            continue;
          }
          EXPECT_NEAR(f.norm(), 1.0, 1e-12);
          Vec2 back;
          ASSERT_TRUE(cam->project(f * 3.7, &back)) << cam->type() << " " << uv.transpose();
          worst = std::max(worst, (back - uv).norm());
        }
      }
    }
    EXPECT_EQ(failures, 0) << cam->type();
    EXPECT_LT(worst, 1e-6) << cam->type();
  }
}

TEST(Camera, ProjectionJacobianMatchesNumeric) {
  for (const auto& cam : testCameras()) {
    for (int v = 10; v < cam->height(); v += 47) {
      for (int u = 10; u < cam->width(); u += 53) {
        Vec3 f;
        ASSERT_TRUE(cam->unproject(Vec2(u, v), &f));
        const Vec3 p = f * 2.5;
        Vec2 uv;
        Mat23 J;
        ASSERT_TRUE(cam->project(p, &uv, &J));
        Mat23 J_num;
        const double h = 1e-6;
        for (int k = 0; k < 3; ++k) {
          Vec3 d = Vec3::Zero();
          d[k] = h;
          Vec2 a, b;
          ASSERT_TRUE(cam->project(p + d, &a));
          ASSERT_TRUE(cam->project(p - d, &b));
          J_num.col(k) = (a - b) / (2 * h);
        }
        EXPECT_LT((J - J_num).norm(), 1e-5 * (1.0 + J.norm())) << cam->type() << "\n"
                                                              << J << "\n"
                                                              << J_num;
      }
    }
  }
}

TEST(Camera, PointOnOpticalAxisAndBehind) {
  for (const auto& cam : testCameras()) {
    Vec2 uv;
    Mat23 J;
    ASSERT_TRUE(cam->project(Vec3(0, 0, 2), &uv, &J));
    EXPECT_TRUE(J.allFinite());
    if (cam->type() == "pinhole-radtan") {
      EXPECT_FALSE(cam->project(Vec3(0.1, 0.1, -1), &uv));
    }
  }
}

TEST(Camera, UnprojectReportsNonConvergence) {
  // r_d = r (1 - 0.5 r^2) peaks at r = 0.816 (r_d = 0.544): a pixel at r_d = 0.8 has no
  // inverse in the monotonic domain, though Gauss-Newton finds a folded-over root.
  PinholeRadtan cam(752, 480, {400, 400, 376, 240}, {-0.5, 0.0, 0.0, 0.0});
  Vec3 f;
  EXPECT_FALSE(cam.unproject(Vec2(376 + 0.8 * 400, 240), &f));
  EXPECT_TRUE(cam.unproject(Vec2(376 + 0.5 * 400, 240), &f));
  // Points past the fold are not projected (they would land back inside the image).
  Vec2 uv;
  EXPECT_FALSE(cam.project(Vec3(1.5, 0, 1), &uv));
  EXPECT_TRUE(cam.project(Vec3(0.5, 0, 1), &uv));
}

TEST(Camera, DoubleSphereKnownValuesAndDomain) {
  // xi = 0, alpha = 0.5: d2 = |p|, den = (|p| + z) / 2, i.e. a stereographic-like map.
  DoubleSphere ds(100, 100, {10, 10, 50, 50}, {0.0, 0.5});
  Vec2 uv;
  ASSERT_TRUE(ds.project(Vec3(3, 0, 4), &uv));
  EXPECT_NEAR(uv.x(), 50 + 10 * 3.0 / 4.5, 1e-12);
  EXPECT_NEAR(uv.y(), 50, 1e-12);
  // On the optical axis the model is a pinhole with focal f: u = cx + f x / z near the axis.
  ASSERT_TRUE(ds.project(Vec3(1e-7, 0, 1), &uv));
  EXPECT_NEAR((uv.x() - 50) / 1e-7, 10.0, 1e-6);
  // alpha > 0.5 bounds the image: a normalized radius beyond 1/sqrt(2 alpha - 1) has no ray.
  DoubleSphere bounded(1000, 1000, {100, 100, 500, 500}, {0.0, 0.75});
  Vec3 f;
  EXPECT_TRUE(bounded.unproject(Vec2(500 + 100 * 1.3, 500), &f));   // r^2 = 1.69 < 2
  EXPECT_FALSE(bounded.unproject(Vec2(500 + 100 * 1.5, 500), &f));  // r^2 = 2.25 > 2
  // Points far behind the camera (z <= -w2 |p|) are refused, not folded onto the image.
  DoubleSphere wide(640, 480, {150, 150, 320, 240}, {0.5, 0.3});
  EXPECT_FALSE(wide.project(Vec3(0.01, 0, -1), &uv));
  EXPECT_TRUE(wide.project(Vec3(1, 0, -0.1), &uv));  // 95.7 degrees off axis: in view
  EXPECT_THROW(DoubleSphere(10, 10, {1, 1, 5, 5}, {0.1, 0.0}), std::invalid_argument);
  EXPECT_THROW(DoubleSphere(10, 10, {1, 1, 5, 5}, {0.1, 1.5}), std::invalid_argument);
  EXPECT_THROW(DoubleSphere(10, 10, {1, 1, 5, 5}, {0.1}), std::invalid_argument);
}

TEST(Camera, FactoryNamesAndErrors) {
  // Kalibr's "ds" orders intrinsics xi alpha fu fv pu pv.
  const auto ds = makeCamera("ds", "none", 512, 512, {-0.17, 0.59, 158, 157, 254, 256}, {});
  EXPECT_EQ(ds->type(), "double-sphere");
  EXPECT_EQ(ds->params(), (std::vector<double>{158, 157, 254, 256, -0.17, 0.59}));
  EXPECT_EQ(makeCamera("double-sphere", "", 512, 512, {158, 157, 254, 256}, {-0.17, 0.59})->params(),
            ds->params());
  EXPECT_THROW(makeCamera("ds", "none", 10, 10, {1, 1, 5, 5}, {}), std::invalid_argument);
  EXPECT_EQ(makeCamera("pinhole", "radtan", 10, 10, {1, 1, 5, 5}, {0, 0, 0, 0})->type(),
            "pinhole-radtan");
  EXPECT_EQ(makeCamera("pinhole", "equidistant", 10, 10, {1, 1, 5, 5}, {0, 0, 0, 0})->type(),
            "kannala-brandt");
  EXPECT_THROW(makeCamera("omni", "radtan", 10, 10, {1, 1, 5, 5}, {}), std::invalid_argument);
  EXPECT_THROW(makeCamera("pinhole", "radtan", 10, 10, {1, 1, 5}, {}), std::invalid_argument);
  EXPECT_THROW(makeCamera("pinhole", "radtan", 0, 10, {1, 1, 5, 5}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace gvio
