#include "gvio/sim/degradations.hpp"

#include <gtest/gtest.h>

namespace gvio::sim {
namespace {

TEST(ParseDegradations, ReadsNamesStrengthsAndWindows) {
  const auto d = parseDegradations("blur,lowlight:0.8,dynamic:1@3-7.5");
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].name, "blur");
  EXPECT_EQ(d[0].strength, 0.5);
  EXPECT_FALSE(d[0].has_window);
  EXPECT_EQ(d[1].strength, 0.8);
  EXPECT_TRUE(d[2].has_window);
  EXPECT_EQ(d[2].t0, 3.0);
  EXPECT_EQ(d[2].t1, 7.5);
  EXPECT_TRUE(parseDegradations("").empty());
  for (const char* bad : {"fog", "blur:2", "blur:-0.1", "blur:x", "blur@3", "blur@5-2"}) {
    EXPECT_THROW(parseDegradations(bad), std::invalid_argument) << bad;
  }
}

struct ModelFixture {
  SplineTrajectory traj =
      makeTrajectory(MotionPreset::kMedium, 1, 20.0, Aabb{Vec3(-4, -4, 1), Vec3(4, 4, 2)});
  World world;
  DegradationModel make(const std::string& list, bool noise_free = true) {
    SensorNoise n;
    n.noise_free = noise_free;
    return DegradationModel(parseDegradations(list), 5, traj, SE3(), 20.0, 64, 48, n, &world);
  }
};

double meanOf(const DegradationModel& m, int cam, int frame, double t, float radiance) {
  cv::Mat out;
  m.finishImage(cam, frame, t, cv::Mat(48, 64, CV_32F, cv::Scalar(radiance)), &out);
  return cv::mean(out)[0];
}

TEST(DegradationModel, WindowsRampInAndOut) {
  ModelFixture f;
  const DegradationModel m = f.make("illumination:0.6@5-8");
  EXPECT_EQ(m.weight("illumination", 2.0), 0.0);
  EXPECT_DOUBLE_EQ(m.weight("illumination", 6.0), 0.6);
  EXPECT_NEAR(m.weight("illumination", 4.85), 0.3, 1e-9);  // halfway up the 0.3 s ramp
  EXPECT_EQ(m.weight("blur", 6.0), 0.0);
  // lowtexture without a window: 4 s segments every 10 s from 5 s.
  const DegradationModel lt = f.make("lowtexture:1");
  EXPECT_EQ(lt.textureContrast(2.0), 1.0f);
  EXPECT_NEAR(lt.textureContrast(7.0), 0.0f, 1e-6);
  EXPECT_EQ(lt.textureContrast(12.0), 1.0f);
}

TEST(DegradationModel, PhotometricEffectsGoTheRightWay) {
  ModelFixture f;
  const DegradationModel none = f.make("");
  EXPECT_NEAR(meanOf(none, 0, 0, 1.0, 0.5f), 127.5, 0.6);
  EXPECT_NEAR(meanOf(f.make("lowlight:1"), 0, 0, 1.0, 0.5f), 0.2 * 127.5, 0.6);
  const DegradationModel exp = f.make("exposure:0.5");
  EXPECT_GT(meanOf(exp, 1, 0, 1.0, 0.4f), 1.25 * meanOf(exp, 0, 0, 1.0, 0.4f));
  // Flicker: frame-to-frame gain changes, the same for both cameras.
  const DegradationModel fl = f.make("flicker:1");
  EXPECT_GT(std::abs(fl.gain(0, 3, 1.0) - fl.gain(0, 4, 1.05)), 1e-3);
  EXPECT_EQ(fl.gain(0, 3, 1.0), fl.gain(1, 3, 1.0));
}

TEST(DegradationModel, LowlightIsNoisierThanNormal) {
  ModelFixture f;
  auto noise_std = [](const DegradationModel& m) {
    cv::Mat out;
    m.finishImage(0, 0, 1.0, cv::Mat(48, 64, CV_32F, cv::Scalar(0.5f)), &out);
    cv::Scalar mean, sd;
    cv::meanStdDev(out, mean, sd);
    return sd[0];
  };
  const double normal = noise_std(f.make("", false)), dark = noise_std(f.make("lowlight:1", false));
  EXPECT_GT(normal, 0.8);
  EXPECT_LT(normal, 3.5);
  EXPECT_GT(dark, 2.0 * normal);
  EXPECT_EQ(noise_std(f.make("", true)), 0.0);
}

TEST(DegradationModel, BlurAveragesOverASymmetricExposure) {
  ModelFixture f;
  EXPECT_EQ(f.make("").exposureOffsets(1.0), std::vector<double>{0.0});
  const auto off = f.make("blur:1").exposureOffsets(1.0);
  ASSERT_GE(off.size(), 5u);
  EXPECT_NEAR(off.front(), -off.back(), 1e-12);
  EXPECT_NEAR(off.back() - off.front(), 0.02 * (1.0 - 1.0 / off.size()), 1e-12);
}

TEST(DegradationModel, DynamicBodiesCrossInFrontOfTheCamera) {
  ModelFixture f;
  const size_t textures_before = f.world.textures.size();
  const DegradationModel m = f.make("dynamic:1");
  EXPECT_GT(f.world.textures.size(), textures_before);
  int seen = 0;
  for (double t = 0.5; t < 20.0; t += 0.5) {
    const auto bodies = m.dynamicBodies(t);
    const auto later = m.dynamicBodies(t + 0.1);
    for (size_t i = 0; i < std::min(bodies.size(), later.size()); ++i) {
      // They move (~0.6-1.6 m/s): 6-16 cm in 0.1 s.
      const double step = (later[i].worldCentre() - bodies[i].worldCentre()).norm();
      if (step > 0.05 && step < 0.17) ++seen;
    }
  }
  EXPECT_GT(seen, 5);
}

}  // namespace
}  // namespace gvio::sim
