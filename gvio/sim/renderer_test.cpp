#include "gvio/sim/renderer.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "gvio/sim/rng.hpp"

namespace gvio::sim {
namespace {

void dumpIfAsked(const std::string& name, const cv::Mat& radiance) {
  const char* dir = std::getenv("GVIO_SIM_DUMP");
  if (!dir) return;
  cv::Mat u8;
  radiance.convertTo(u8, CV_8U, 255.0);
  cv::imwrite(std::string(dir) + "/" + name + ".png", u8);
}

// A shared world and renderer (building textures and rays takes ~1 s).
struct Scene {
  World world;
  RigCalibration rig = eurocRig();
  SplineTrajectory traj;
  std::unique_ptr<Renderer> renderer;
  explicit Scene(SceneKind kind) {
    const Aabb box = sceneFlightBox(kind, 4);
    traj = makeTrajectory(MotionPreset::kMedium, 4, 6.0, box, 1.0);
    std::vector<Vec3> path;
    for (double t = 0; t < 7.0; t += 0.1) path.push_back(traj.pose(t).translation());
    world = makeWorld(kind, 4, path);
    renderer = std::make_unique<Renderer>(world, rig.stereo, 2);
  }
  SE3 T_w_c(double t, int cam) const { return traj.pose(t) * rig.stereo.T_b_c(cam); }
};

Scene& roomScene() {
  static Scene s(SceneKind::kRoom);
  return s;
}

TEST(Renderer, PixelCentreHitsReprojectOntoTheirPixel) {
  Scene& s = roomScene();
  const CameraModel& cam = s.rig.stereo.camera(0);
  double max_err = 0.0;
  int n = 0;
  for (double t : {1.5, 3.0, 4.5}) {
    const SE3 T_w_c = s.T_w_c(t, 0);
    for (int y = 3; y < cam.height(); y += 37) {
      for (int x = 2; x < cam.width(); x += 41) {
        Vec3 p_w;
        ASSERT_TRUE(s.renderer->pixelHit(0, T_w_c, x, y, {}, &p_w));
        Vec2 uv;
        ASSERT_TRUE(cam.project(T_w_c.inverse() * p_w, &uv));
        max_err = std::max(max_err, (uv - Vec2(x, y)).norm());
        ++n;
      }
    }
  }
  std::printf("[ measured ] max reprojection error of %d pixel-centre hits: %.3g px\n", n, max_err);
  EXPECT_LT(max_err, 0.01);
}

TEST(Renderer, DepthIsTheCameraZOfThePixelHit) {
  Scene& s = roomScene();
  const SE3 T_w_c = s.T_w_c(2.5, 0);
  cv::Mat rad, depth;
  s.renderer->renderParallel(0, T_w_c, {}, &rad, &depth, 2);
  dumpIfAsked("room_left", rad);
  for (int y = 10; y < depth.rows; y += 53) {
    for (int x = 7; x < depth.cols; x += 61) {
      Vec3 p_w;
      ASSERT_TRUE(s.renderer->pixelHit(0, T_w_c, x, y, {}, &p_w));
      const double z = (T_w_c.inverse() * p_w).z();
      EXPECT_NEAR(depth.at<float>(y, x), z, 1e-4 * z);
    }
  }
}

TEST(Renderer, RoomImagesAreTexturedAndCornerRich) {
  Scene& s = roomScene();
  for (double t : {0.5, 3.0, 5.5}) {
    cv::Mat rad, u8;
    s.renderer->renderParallel(1, s.T_w_c(t, 1), {}, &rad, nullptr, 2);
    rad.convertTo(u8, CV_8U, 255.0);
    cv::Scalar mean, stddev;
    cv::meanStdDev(u8, mean, stddev);
    std::vector<cv::KeyPoint> kp;
    cv::FAST(u8, kp, 20);
    std::printf("[ measured ] t=%.1f mean %.0f std %.0f FAST corners %zu\n", t, mean[0], stddev[0],
                kp.size());
    EXPECT_GT(mean[0], 40);
    EXPECT_LT(mean[0], 210);
    EXPECT_GT(stddev[0], 15);
    EXPECT_GT(kp.size(), 300u);
  }
}

TEST(Renderer, StreetHasSkyWithZeroDepthAndTexturedSurfaces) {
  static Scene s(SceneKind::kStreet);
  cv::Mat rad, depth, u8;
  s.renderer->renderParallel(0, s.T_w_c(2.0, 0), {}, &rad, &depth, 2);
  dumpIfAsked("street_left", rad);
  rad.convertTo(u8, CV_8U, 255.0);
  std::vector<cv::KeyPoint> kp;
  cv::FAST(u8, kp, 20);
  const double valid = cv::countNonZero(depth > 0) / static_cast<double>(depth.total());
  std::printf("[ measured ] street: %.0f%% pixels with depth, %zu FAST corners\n", 100 * valid,
              kp.size());
  EXPECT_GT(valid, 0.3);
  EXPECT_GT(kp.size(), 200u);
}

// A white box edge in front of a black wall, rendered with 8x8 samples per pixel: the
// anti-aliased edge sits where the calibration projects the box's edge (< 0.1 px).
TEST(Renderer, RenderedEdgeLandsWhereTheEdgeProjects) {
  auto constant = [](uint8_t value) {
    Texture t;
    for (int s = 16; s >= 1; s /= 2) t.levels.push_back(cv::Mat(s, s, CV_8U, cv::Scalar(value)));
    t.mean = value / 255.0f;
    t.finalize();
    return t;
  };
  World w;
  w.textures = {constant(0), constant(255)};
  w.has_room = true;
  w.room.lo = Eigen::Vector3f(-10, -10, -10);
  w.room.hi = Eigen::Vector3f(10, 10, 10);
  Box b;
  b.lo = Eigen::Vector3f(-5, -5, 2.0);  // the box's x = 0.3 edge faces the camera at z = 2
  b.hi = Eigen::Vector3f(0.3, 5, 3.0);
  for (int f = 0; f < 6; ++f) b.texture[f] = 1;
  w.boxes.push_back(b);
  w.finalize();
  // A small camera with EuRoC-like distortion keeps the 8x8 ray table small.
  auto cam = std::make_shared<PinholeRadtan>(160, 120, std::vector<double>{100, 100, 81.3, 58.7},
                                             std::vector<double>{-0.28, 0.07, 2e-4, 2e-5});
  StereoCalibration rig(cam, cam, SE3(), SE3(), 20.0);
  Renderer r(w, rig, 8);
  const SE3 T_w_c(so3::expQuat(Vec3(0.02, -0.05, 0.03)), Vec3(0.0, 0.0, 0.0));
  cv::Mat rad;
  r.render(0, T_w_c, {}, &rad, nullptr);
  double max_err = 0.0;
  for (int y = 20; y < 100; y += 5) {
    // Where the edge line x = 0.3, z = 2 crosses this row (bisection on the projection).
    double lo = -2.0, hi = 2.0, x_proj = 0.0;
    for (int it = 0; it < 60; ++it) {
      const double m = 0.5 * (lo + hi);
      Vec2 uv;
      cam->project(T_w_c.inverse() * Vec3(0.3, m, 2.0), &uv);
      (uv.y() < y ? lo : hi) = m;
      x_proj = uv.x();
    }
    // Coverage: the white box fills the row from its left border (x = -0.5) to the edge.
    double white = 0.0;
    for (int x = 0; x < rad.cols; ++x) white += rad.at<float>(y, x);
    const double x_edge = -0.5 + white;
    max_err = std::max(max_err, std::abs(x_edge - x_proj));
  }
  std::printf("[ measured ] rendered vs projected edge: max %.3f px\n", max_err);
  EXPECT_LT(max_err, 0.1);
}

}  // namespace
}  // namespace gvio::sim
