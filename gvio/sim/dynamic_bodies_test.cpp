#include "gvio/sim/dynamic_bodies.hpp"
#include "gvio/sim/degradations.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "gvio/core/camera.hpp"
#include "gvio/sim/renderer.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/truth.hpp"

namespace gvio::sim {
namespace {

// Pixels whose depth changes when the moving bodies are added (the truth/dynamic mask).
cv::Mat bodyMask(const Renderer& r, int cam, const SE3& T_w_c, const std::vector<Box>& bodies,
                 cv::Mat* depth_with = nullptr) {
  cv::Mat rad, with, without;
  FrameScene scene;
  scene.dynamic = &bodies;
  r.render(cam, T_w_c, scene, &rad, &with);
  r.render(cam, T_w_c, FrameScene{}, &rad, &without);
  if (depth_with) *depth_with = with;
  return cv::abs(with - without) > 1e-4f;
}

// A rotated box seen through a distortion-free pinhole: its mask is the convex hull of its
// eight projected corners (a silhouette computed without any ray casting).
TEST(RotatingBox, RenderedMaskIsTheHullOfItsProjectedCorners) {
  World w;
  Rng rng(3);
  w.textures.push_back(makeTexture(TextureKind::kNoise, 20.0, 20.0, 0.05, &rng));
  w.has_room = true;
  w.room.lo = Eigen::Vector3f(-10, -10, -5);
  w.room.hi = Eigen::Vector3f(10, 10, 8);
  w.finalize();
  auto cam = std::make_shared<PinholeRadtan>(752, 480, std::vector<double>{458, 457, 367, 248},
                                             std::vector<double>{});
  const StereoCalibration rig(cam, cam, SE3(), SE3(Mat3::Identity(), Vec3(0.11, 0, 0)));
  const Renderer r(w, rig, 1);
  Box b;
  b.rotated = true;
  b.lo = Eigen::Vector3f(-0.6f, -0.4f, -0.3f);
  b.hi = -b.lo;
  b.R_w_o = so3::exp(Vec3(0.4, -0.7, 0.3)).cast<float>();
  b.centre = Eigen::Vector3f(0.2f, -0.1f, 3.0f);
  const cv::Mat mask = bodyMask(r, 0, SE3(), {b});
  std::vector<cv::Point2f> corners, hull;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f l((i & 1) ? b.hi.x() : b.lo.x(), (i & 2) ? b.hi.y() : b.lo.y(),
                            (i & 4) ? b.hi.z() : b.lo.z());
    Vec2 uv;
    ASSERT_TRUE(cam->project((b.centre + b.R_w_o * l).cast<double>(), &uv));
    corners.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
  }
  cv::convexHull(corners, hull);
  int wrong = 0, inside = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      const double d = cv::pointPolygonTest(hull, cv::Point2f(x, y), true);
      const bool in = mask.at<uint8_t>(y, x) != 0;
      inside += in;
      if ((d > 0.5 && !in) || (d < -0.5 && in)) ++wrong;  // away from the silhouette's edge
    }
  const double area = cv::contourArea(hull);
  std::printf("[ measured ] rotated box: %d px masked, hull %.0f px^2, %d wrong\n", inside, area,
              wrong);
  EXPECT_EQ(wrong, 0);
  EXPECT_NEAR(inside, area, 0.01 * area);
  EXPECT_GT(area, 20000);
  // And the depth there is that of the box's surface: the hit lies on it.
  Vec3 p;
  FrameScene scene;
  const std::vector<Box> bodies = {b};
  scene.dynamic = &bodies;
  ASSERT_TRUE(r.pixelHit(0, SE3(), 380, 250, scene, &p));
  EXPECT_LT(distanceToBox(b, p), 1e-4);
  const Vec3 q = b.R_w_o.cast<double>().transpose() * (p - b.centre.cast<double>());
  EXPECT_NEAR((q.cwiseAbs() - b.hi.cast<double>()).cwiseAbs().minCoeff(), 0.0, 1e-4);
}

struct RoomAlongPath {
  SplineTrajectory traj;
  World world;
  SE3 T_b_c0 = eurocRig().stereo.T_b_c(0);
  explicit RoomAlongPath(double seconds, uint64_t seed = 4) {
    traj = makeTrajectory(MotionPreset::kMedium, seed, seconds,
                          sceneFlightBox(SceneKind::kRoom, seed), 1.0);
    std::vector<Vec3> path;
    for (double t = 0; t <= seconds + 0.3; t += 0.05) path.push_back(traj.pose(t).translation());
    world = makeWorld(SceneKind::kRoom, seed, path);
  }
  SE3 cam(double t) const { return traj.pose(t) * T_b_c0; }
};

TEST(MovingBodies, RotateAtTheDocumentedRatesAndKeepOffTheCamera) {
  RoomAlongPath s(30.0);
  for (double strength : {0.3, 0.6, 1.0}) {
    const auto bodies = makeMovingBodies(strength, 7, s.traj, s.T_b_c0, 30.0, &s.world);
    int large = 0;
    for (const MovingBody& b : bodies) {
      const double rate = b.omega_w.norm();
      if (b.large) {
        ++large;
        EXPECT_GE(rate, 0.05);
        EXPECT_LE(rate, 0.12);
        EXPECT_NEAR(std::abs(b.omega_w.z()), rate, 1e-12);  // about the vertical
      } else {
        EXPECT_GE(rate, strength * 0.5 - 1e-12);
        EXPECT_LE(rate, strength * 2.0 + 1e-12);
      }
      // The rendered box turns by |omega| dt and moves by |v| dt.
      const double t = b.t_cross + 0.3, dt = 0.1;
      const Box a = b.boxAt(t), c = b.boxAt(t + dt);
      const Eigen::AngleAxisd turn(Mat3((c.R_w_o * a.R_w_o.transpose()).cast<double>()));
      EXPECT_NEAR(turn.angle(), rate * dt, 1e-5);
      EXPECT_NEAR((c.centre - a.centre).cast<double>().norm(), b.velocity.norm() * dt, 1e-5);
      for (double u = std::max(0.0, b.t_cross - b.window()); u <= b.t_cross + b.window(); u += 0.05)
        ASSERT_GE(distanceToBox(b.boxAt(u), s.cam(u).translation()), 0.29);
    }
    EXPECT_EQ(large, strength >= 0.9 ? 2 : 0) << strength;
    EXPECT_GE(bodies.size(), 0.8 * std::lround(3.0 * (1 + 5 * strength)) + large) << strength;
  }
}

TEST(MovingBodies, LargeOnesCoverMostOfTheViewForAWhileAtStrengthOne) {
  RoomAlongPath s(30.0);
  const auto bodies = makeMovingBodies(1.0, 7, s.traj, s.T_b_c0, 30.0, &s.world);
  s.world.finalize();
  const Renderer r(s.world, eurocRig().stereo, 1);
  double best = 0.0;
  int covered = 0;
  for (const MovingBody& b : bodies) {
    if (!b.large) continue;
    for (double dt = -0.5; dt <= 0.5; dt += 0.25) {
      const double t = b.t_cross + dt;
      std::vector<Box> boxes;
      for (const MovingBody& o : bodies)
        if (std::abs(t - o.t_cross) <= o.window()) boxes.push_back(o.boxAt(t));
      const cv::Mat mask = bodyMask(r, 0, s.cam(t), boxes);
      const double frac = cv::countNonZero(mask) / static_cast<double>(mask.total());
      best = std::max(best, frac);
      covered += frac > 0.5;
    }
  }
  std::printf("[ measured ] large bodies: best coverage %.2f, %d of 10 sampled frames > 50%%\n",
              best, covered);
  EXPECT_GT(best, 0.5);
  EXPECT_GE(covered, 3);
}

TEST(NearObjects, ThePathPassesThemAt30cmTo1mWithDisparitiesOver60px) {
  RoomAlongPath s(20.0);
  const size_t static_boxes = s.world.boxes.size();
  const World plain = s.world;
  const auto near = addNearObjects(1.0, -1e9, 1e9, 5, s.traj, s.T_b_c0, 20.0, &s.world);
  const int n = static_cast<int>(std::lround(19.0 / 10.0 * 6.0));
  EXPECT_GE(static_cast<int>(near.size()), (2 * n) / 3);  // some moments have no clear spot
  EXPECT_LE(static_cast<int>(near.size()), n);
  EXPECT_EQ(s.world.boxes.size(), static_boxes + near.size());
  s.world.finalize();
  const StereoCalibration rig = eurocRig().stereo;
  const Renderer with(s.world, rig, 1), without(plain, rig, 1);
  for (const NearObject& o : near) {
    const Box& b = s.world.boxes[o.box];
    double pass = 1e9;  // closest horizontal approach of the camera centre
    for (double t = 0; t <= 20.3; t += 0.005) {
      const Vec3 p = s.cam(t).translation();
      pass = std::min(pass, std::hypot(std::max({b.lo.x() - p.x(), 0.0, p.x() - b.hi.x()}),
                                       std::max({b.lo.y() - p.y(), 0.0, p.y() - b.hi.y()})));
    }
    EXPECT_GE(pass, 0.29);
    EXPECT_LE(pass, 1.0);
    // At the nearest frame time the object fills a patch whose true disparity is > 60 px.
    const double t = 0.05 * std::round(o.t / 0.05);
    auto wide = [&](const Renderer& r) {
      cv::Mat rad, depth;
      r.render(0, s.cam(t), FrameScene{}, &rad, &depth);
      int count = 0;
      for (int y = 2; y < 480; y += 4)
        for (int x = 2; x < 752; x += 4) {
          Vec2 uv_r;
          if (trueStereoMatch(depth, Vec2(x, y), rig, &uv_r) && x - uv_r.x() > 60) ++count;
        }
      return count;
    };
    const int w = wide(with), w0 = wide(without);
    std::printf(
        "[ measured ] near object at %.2f s (depth %.2f m): passed at %.2f m, %d grid "
        "points with disparity > 60 px (%d without it)\n",
        o.t, o.depth, pass, w, w0);
    EXPECT_GE(o.depth, 0.35);
    EXPECT_LE(o.depth, 0.7);
    EXPECT_GT(w, w0 + 100);
  }
}

TEST(NearObjects, AreAddedByTheDegradationWithinItsWindow) {
  RoomAlongPath s(20.0);
  const size_t before = s.world.boxes.size();
  const DegradationModel m(parseDegradations("nearobjects:1@5-15"), 3, s.traj, s.T_b_c0, 20.0,
                           752, 480, SensorNoise{}, &s.world);
  ASSERT_GE(m.nearObjects().size(), 4u);
  EXPECT_LE(m.nearObjects().size(), 6u);  // round(10 s / 10 * (2 + 4))
  EXPECT_EQ(s.world.boxes.size(), before + m.nearObjects().size());
  for (const NearObject& o : m.nearObjects()) {
    EXPECT_GE(o.t, 5.0);
    EXPECT_LE(o.t, 15.0);
  }
  EXPECT_TRUE(m.dynamicBodies(10.0).empty());
}

}  // namespace
}  // namespace gvio::sim
