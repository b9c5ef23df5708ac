#include "gvio/sim/photometric.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "gvio/sim/degradations.hpp"
#include "gvio/sim/renderer.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/simulator.hpp"

namespace gvio::sim {
namespace {

TEST(Vignette, IsTheDocumentedFalloffPerLens) {
  const int w = 752, h = 480;
  for (int c = 0; c < 2; ++c) {
    const VignetteLens L = vignetteLens(c);
    // 1 at the lens's optical centre, (1 + a s r^2)^-2 elsewhere.
    EXPECT_NEAR(vignetteFactor(L, 1.0, w, h, 375.5 + L.dx, 239.5 + L.dy), 1.0, 1e-12);
    const double R2 = 0.25 * (w * w + h * h);
    const double r2 = (std::pow(10 - 375.5 - L.dx, 2) + std::pow(20 - 239.5 - L.dy, 2)) / R2;
    EXPECT_NEAR(vignetteFactor(L, 0.5, w, h, 10, 20), std::pow(1 + 0.5 * L.a * r2, -2), 1e-12);
    // At s = 1 the corners lose 60-70 %.
    for (const auto& [x, y] : {std::pair{0, 0}, {w - 1, 0}, {0, h - 1}, {w - 1, h - 1}}) {
      const double v = vignetteFactor(L, 1.0, w, h, x, y);
      EXPECT_GT(v, 0.30) << c;
      EXPECT_LT(v, 0.40) << c;
    }
    EXPECT_EQ(vignetteFactor(L, 0.0, w, h, 0, 0), 1.0);
  }
  EXPECT_NE(vignetteLens(0).a, vignetteLens(1).a);
  EXPECT_NE(vignetteLens(0).dx, vignetteLens(1).dx);
}

TEST(Vignette, FinishedPixelsAreTheRadianceTimesTheFalloff) {
  const SplineTrajectory traj =
      makeTrajectory(MotionPreset::kSlow, 1, 5.0, Aabb{Vec3(-2, -2, 1), Vec3(2, 2, 2)});
  SensorNoise n;
  n.noise_free = true;
  World world;
  const DegradationModel m(parseDegradations("vignette:1"), 3, traj, SE3(), 5.0, 64, 48, n, &world);
  for (int c = 0; c < 2; ++c) {
    cv::Mat out;
    m.finishImage(c, 0, 1.0, cv::Mat(48, 64, CV_32F, cv::Scalar(0.8f)), &out);
    for (int y = 0; y < 48; y += 7)
      for (int x = 0; x < 64; x += 9) {
        const double v = 204.0 * vignetteFactor(vignetteLens(c), 1.0, 64, 48, x, y);
        EXPECT_EQ(out.at<uint8_t>(y, x), std::lround(v)) << x << "," << y;
      }
  }
}

TEST(AutoExposure, StepResponseHasTheDocumentedLagAndSteps) {
  const AutoExposureParams p = autoExposureParams(1.0, 0, 7);
  EXPECT_EQ(p.step_db, 4.0);
  EXPECT_EQ(p.period, 4);
  EXPECT_DOUBLE_EQ(p.dead_band_db, 2.4);
  AutoExposure ae(p);
  // The scene is twice as bright as the target: -6.02 dB = -1.5 steps, rounded to two 4 dB
  // steps at the first update (it overshoots to -1.98 dB, inside the 2.4 dB band).
  const double scene_dn = 2.0 * p.target_dn;
  std::vector<double> e;
  for (int k = 0; k < 16; ++k) {
    e.push_back(ae.exposure());
    ae.update(k, scene_dn * ae.exposure());
  }
  const double two_steps = std::pow(10.0, -8.0 / 20.0);
  for (int k = 0; k < 16; ++k) {
    // Metered on frame `phase`, applied from the next frame; then inside the dead band.
    EXPECT_DOUBLE_EQ(e[k], k <= p.phase ? 1.0 : two_steps) << k;
  }
  // Four times too dark: +12 dB, at most 2 steps (8 dB) per update, every 4 frames: +8 dB,
  // then +4 dB (4.04 dB left), then inside the band (0.04 dB).
  AutoExposure dark(p);
  std::vector<double> d;
  for (int k = 0; k < 24; ++k) {
    d.push_back(dark.exposure());
    dark.update(k, 0.25 * p.target_dn * dark.exposure());
  }
  EXPECT_DOUBLE_EQ(d[p.phase], 1.0);
  EXPECT_DOUBLE_EQ(d[p.phase + 1], std::pow(10.0, 8.0 / 20.0));
  EXPECT_DOUBLE_EQ(d[p.phase + 4], std::pow(10.0, 8.0 / 20.0));
  EXPECT_DOUBLE_EQ(d[p.phase + 5], std::pow(10.0, 12.0 / 20.0));
  EXPECT_DOUBLE_EQ(d[23], std::pow(10.0, 12.0 / 20.0));
  // The right camera updates half a period later; at s = 0 every frame in 1 dB steps.
  EXPECT_EQ(autoExposureParams(1.0, 1, 7).phase, (p.phase + 2) % 4);
  EXPECT_EQ(autoExposureParams(0.0, 0, 7).period, 1);
  EXPECT_EQ(autoExposureParams(0.0, 0, 7).step_db, 1.0);
  // Saturation: the metered mean is that of the clipped 8-bit image.
  EXPECT_DOUBLE_EQ(meteredMean({100.f, 200.f}, 2.0), (200.0 + 255.0) / 2);
}

TEST(AutoExposure, LeftAndRightStepAtDifferentFramesAlongAPath) {
  const RigCalibration rig = eurocRig();
  const uint64_t seed = 4;
  const SplineTrajectory traj =
      makeTrajectory(MotionPreset::kFast, seed, 20.0, sceneFlightBox(SceneKind::kRoom, seed), 0.5);
  std::vector<Vec3> path;
  for (double t = 0; t < 20.3; t += 0.1) path.push_back(traj.pose(t).translation());
  World world = makeWorld(SceneKind::kRoom, seed, path);
  SensorNoise n;
  DegradationModel m(parseDegradations("autoexposure:1,illumination:1"), seed, traj,
                     rig.stereo.T_b_c(0), 20.0, 752, 480, n, &world);
  world.finalize();
  const Renderer r(world, rig.stereo, 1);
  std::vector<double> times;
  for (int k = 0; k < 400; ++k) times.push_back(0.05 * k);
  m.runAutoExposure(r, traj, rig.stereo, times);
  std::set<int> changed[2];
  int big = 0;
  for (int c = 0; c < 2; ++c) {
    const AutoExposureParams p = autoExposureParams(1.0, c, seed);
    for (int k = 1; k < 400; ++k) {
      const double ratio_db = 20.0 * std::log10(m.exposure(c, k) / m.exposure(c, k - 1));
      if (std::abs(ratio_db) < 1e-6) continue;
      changed[c].insert(k);
      // Whole 4 dB steps, at most two, only right after an update frame.
      EXPECT_NEAR(std::abs(ratio_db), std::abs(ratio_db) > 6.0 ? 8.0 : 4.0, 1e-4) << k;
      EXPECT_EQ((k - 1 - p.phase) % p.period, 0) << k;
      big += std::abs(ratio_db) > 6.0;
      // The image gain jumps by the same factor (the other gains are smooth).
      const double g = m.gain(c, k, times[k]) / m.gain(c, k - 1, times[k - 1]);
      EXPECT_NEAR(20.0 * std::log10(g), ratio_db, 0.5) << k;
    }
  }
  std::printf("[ measured ] exposure changes: left %zu, right %zu frames, %d of 2.5x\n",
              changed[0].size(), changed[1].size(), big);
  EXPECT_GE(changed[0].size(), 3u);
  EXPECT_GE(changed[1].size(), 3u);
  for (int k : changed[0]) EXPECT_EQ(changed[1].count(k), 0u) << k;
}

// A 10 x 10 x 4 m room with plain faces; the floor glossy.
std::unique_ptr<World> plainRoom() {
  auto w = std::make_unique<World>();
  Rng rng(5);
  w->has_room = true;
  w->room.lo = Eigen::Vector3f(-5, -5, 0);
  w->room.hi = Eigen::Vector3f(5, 5, 4);
  for (int f = 0; f < 6; ++f) {
    w->textures.push_back(makeTexture(TextureKind::kPlain, 10, 10, 0.02, &rng));
    w->room.texture[f] = f;
    w->room.shade[f] = 0.6f;
  }
  w->textures[4].gloss = 0.8f;
  w->finalize();
  return w;
}

TEST(Specular, IsPhongWithExponent32) {
  SpecularLights L;
  L.lights.emplace_back(3.0f, 0.0f, 2.0f, 1.0f);
  // Seen from (0, 0, 2) the mirror point of the light in the floor is (1.5, 0, 0).
  const float p[3] = {1.5f, 0.0f, 0.0f};
  Eigen::Vector3f d(1.5f, 0.0f, -2.0f);
  d.normalize();
  EXPECT_NEAR(specularRadiance(L, p, 2, d.data(), 0.5f), 0.5 * 1.5, 1e-5);
  // Off the mirror point: k_s s I (r.l)^32, r the view ray mirrored at the floor.
  const float q[3] = {1.3f, 0.1f, 0.0f};
  Eigen::Vector3d dq = Eigen::Vector3d(1.3, 0.1, -2.0).normalized();
  const Eigen::Vector3d l = (Eigen::Vector3d(3, 0, 2) - Eigen::Vector3d(1.3, 0.1, 0)).normalized();
  const double rl = Eigen::Vector3d(dq.x(), dq.y(), -dq.z()).dot(l);
  const Eigen::Vector3f dqf = dq.cast<float>();
  EXPECT_NEAR(specularRadiance(L, q, 2, dqf.data(), 1.0f), 1.5 * std::pow(rl, 32), 1e-4);
  EXPECT_GT(std::pow(rl, 32), 0.01);
  EXPECT_LT(std::pow(rl, 32), 0.99);
  // A light under the floor lights nothing.
  SpecularLights below;
  below.lights.emplace_back(3.0f, 0.0f, -2.0f, 1.0f);
  EXPECT_EQ(specularRadiance(below, p, 2, d.data(), 1.0f), 0.0f);
}

TEST(Specular, HighlightsSitAtEachCamerasMirrorPointNotAtOneSurfacePoint) {
  const std::unique_ptr<World> world = plainRoom();
  const RigCalibration rig = eurocRig();
  const Renderer r(*world, rig.stereo, 1);
  SpecularLights L;
  L.lights.emplace_back(3.0f, 0.0f, 2.0f, 1.0f);
  // cam0 at (0, 0, 2) looking along +x, 45 deg down.
  const Vec3 f(std::sqrt(0.5), 0, -std::sqrt(0.5)), right(0, -1, 0);
  Mat3 R;
  R << right, f.cross(right), f;
  const SE3 T_w_c0(R, Vec3(0, 0, 2));
  const SE3 T_w_b = T_w_c0 * rig.stereo.T_b_c(0).inverse();
  FrameScene scene;
  scene.specular = &L;
  scene.specular_gain = 1.0f;
  Vec3 hit[2];
  for (int c = 0; c < 2; ++c) {
    const SE3 T_w_c = T_w_b * rig.stereo.T_b_c(c);
    cv::Mat rad, plain;
    r.render(c, T_w_c, scene, &rad, nullptr);
    r.render(c, T_w_c, FrameScene{}, &plain, nullptr);
    cv::Point peak;
    double vmax;
    cv::minMaxLoc(rad - plain, nullptr, &vmax, nullptr, &peak);
    EXPECT_NEAR(vmax, 0.8 * 1.5, 0.05);
    ASSERT_TRUE(r.pixelHit(c, T_w_c, peak.x, peak.y, {}, &hit[c]));
    // Mirror point: where the line from the centre to the mirrored light meets the floor.
    const Vec3 C = T_w_c.translation(), Lm(3, 0, -2);
    const Vec3 mirror = C + (Lm - C) * (C.z() / (C.z() + 2.0));
    EXPECT_LT((hit[c] - mirror).norm(), 0.02) << c;
  }
  // The 11 cm baseline moves the highlight by ~5.5 cm on the floor: no single surface point.
  const double moved = (hit[0] - hit[1]).norm();
  std::printf("[ measured ] highlight on the floor: left and right %.3f m apart\n", moved);
  EXPECT_GT(moved, 0.035);
}

TEST(Specular, LightsAndGlossAreDrawnFromTheSeed) {
  for (SceneKind kind : {SceneKind::kRoom, SceneKind::kStreet}) {
    World a = makeWorld(kind, 2);
    const SpecularLights la = makeSpecularLights(&a, 2), lb = makeSpecularLights(&a, 2);
    ASSERT_EQ(la.lights.size(), lb.lights.size());
    EXPECT_GE(la.lights.size(), 4u);
    for (size_t i = 0; i < la.lights.size(); ++i) EXPECT_EQ(la.lights[i], lb.lights[i]);
    int glossy = 0;
    for (const Texture& t : a.textures) glossy += t.gloss > 0;
    EXPECT_GT(glossy, 3);
    const SpecularLights near = nearestLights(la, Eigen::Vector3f::Zero());
    EXPECT_LE(near.lights.size(), static_cast<size_t>(kMaxFrameLights));
  }
}

TEST(Photometric, SameSeedGivesByteIdenticalOutputWithEveryNewEffect) {
  namespace fs = std::filesystem;
  SimOptions o;
  o.seed = 3;
  o.duration_s = 0.15;
  o.standstill_s = 0.05;
  o.textures_dir = std::string(GVIO_SHARED_DIR) + "/fixtures/euroc/V1_01_static95/mav0/cam0/data";
  o.degradations = parseDegradations(
      "vignette:1,autoexposure:1,specular:1,repetitive:0.5,textureless:0.7,illumination:1");
  const std::string tag = std::to_string(::getpid());
  const fs::path a = fs::temp_directory_path() / ("gvio_photo_a_" + tag),
                 b = fs::temp_directory_path() / ("gvio_photo_b_" + tag);
  o.out_dir = a.string();
  o.threads = 2;
  simulate(o);
  o.out_dir = b.string();
  o.threads = 1;  // scheduling must not matter
  simulate(o);
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    EXPECT_EQ(slurp(e.path()), slurp(b / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 10);
  EXPECT_NE(slurp(a / "README.md").find("photos from"), std::string::npos);
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace gvio::sim
