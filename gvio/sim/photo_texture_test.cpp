#include "gvio/sim/photo_texture.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "gvio/sim/renderer.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/world.hpp"

namespace gvio::sim {
namespace {
namespace fs = std::filesystem;

// Real EuRoC frames, read in place.
const std::string kPhotos =
    std::string(GVIO_SHARED_DIR) + "/fixtures/euroc/V1_01_static95/mav0/cam0/data";

TEST(PhotoTextures, APhotoIsResizedToPowersOfTwoWithItsMetricAspectKept) {
  const std::vector<std::string> photos = listPhotos(kPhotos);
  ASSERT_GE(photos.size(), 10u);
  EXPECT_TRUE(std::is_sorted(photos.begin(), photos.end()));
  const Texture t = photoTexture(photos[3]);
  const cv::Mat gray = cv::imread(photos[3], cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(gray.cols, 752);
  ASSERT_EQ(gray.rows, 480);
  // 752 -> 1024 and 480 -> 512 (nearest powers of two in log2); 2 m wide, aspect kept.
  ASSERT_EQ(t.levels[0].cols, 1024);
  ASSERT_EQ(t.levels[0].rows, 512);
  EXPECT_FLOAT_EQ(t.texel_u, 2.0f / 1024);
  EXPECT_FLOAT_EQ(t.texel_v, static_cast<float>(2.0 * 480 / 752 / 512));
  EXPECT_NEAR(t.levels[0].rows * t.texel_v / (t.levels[0].cols * t.texel_u), 480.0 / 752, 1e-6);
  cv::Mat expected;
  cv::resize(gray, expected, cv::Size(1024, 512), 0, 0, cv::INTER_AREA);
  EXPECT_EQ(cv::norm(expected, t.levels[0], cv::NORM_INF), 0.0);
  EXPECT_EQ(t.levels.size(), 11u);  // mip-mapped down to 1 x 1
  EXPECT_NEAR(t.mean * 255.0, cv::mean(expected)[0], 1e-3);
  // Tiled: the lookup wraps around at the photo's metric size.
  EXPECT_FLOAT_EQ(t.sample(0.3f, 0.2f, 0.0f), t.sample(0.3f + 2.0f, 0.2f, 0.0f));
}

TEST(PhotoTextures, EveryStaticFaceGetsAPhotoChosenBySeed) {
  const World base = makeWorld(SceneKind::kRoom, 3);
  auto photoWorld = [&base](uint64_t seed) {
    World w = base;
    applyPhotoTextures(&w, kPhotos, seed);
    return w;
  };
  World a = photoWorld(1), b = photoWorld(1), c = photoWorld(2);
  const size_t procedural = base.textures.size();
  std::vector<int> ta, tb, tc;
  for (const FaceRef& f : staticFaces(&a)) ta.push_back(*f.texture);
  for (const FaceRef& f : staticFaces(&b)) tb.push_back(*f.texture);
  for (const FaceRef& f : staticFaces(&c)) tc.push_back(*f.texture);
  EXPECT_EQ(ta, tb);
  for (int i : ta) {
    EXPECT_GE(i, static_cast<int>(procedural));  // a photo, not a procedural texture
    EXPECT_EQ(a.textures[i].levels[0].cols, 1024);
  }
  // Seed-dependent choice: the photos decoded differ in order/content.
  bool differs = false;
  for (size_t k = 0; k < ta.size(); ++k)
    differs |= cv::norm(a.textures[ta[k]].levels[0], c.textures[tc[k]].levels[0], cv::NORM_INF) > 0;
  EXPECT_TRUE(differs);
}

TEST(PhotoTextures, BadFoldersAndFilesAreNamed) {
  const fs::path dir = fs::temp_directory_path() / ("gvio_photo_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  try {
    listPhotos(dir.string());
    ADD_FAILURE() << "empty folder accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
  }
  std::ofstream(dir / "broken.png") << "not a png";
  try {
    World w = makeWorld(SceneKind::kRoom, 3);
    applyPhotoTextures(&w, dir.string(), 1);
    ADD_FAILURE() << "undecodable photo accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(listPhotos((dir / "missing").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST(Repetitive, TextureIsStrictlyPeriodicWithTheDocumentedPeriod) {
  Rng rng(3);
  for (int p : {8, 16, 32}) {
    const Texture t = periodicTexture(p, 3.3, 2.1, &rng);
    const cv::Mat& L = t.levels[0];
    EXPECT_FLOAT_EQ(t.texel_u, 0.01f);
    EXPECT_EQ(L.cols % p, 0);
    EXPECT_EQ(L.rows % p, 0);
    EXPECT_GE(L.cols * 0.01, 3.3);
    for (int y = 0; y < L.rows; ++y)
      for (int x = 0; x < L.cols; ++x) {
        ASSERT_EQ(L.at<uint8_t>(y, x), L.at<uint8_t>(y % p, x % p)) << p << ": " << x << "," << y;
      }
    // Not trivially periodic: the tile has structure.
    double lo, hi;
    cv::minMaxLoc(L(cv::Rect(0, 0, p, p)), &lo, &hi);
    EXPECT_GT(hi - lo, 10.0);
  }
}

TEST(Repetitive, RenderedPeriodIsFxTimesPeriodOverDepth) {
  // A wall 3 m in front of cam0 with a 16 cm periodic texture.
  World w;
  Rng rng(8);
  w.has_room = true;
  w.room.lo = Eigen::Vector3f(-1, -4, -2);
  w.room.hi = Eigen::Vector3f(3, 4, 2);
  for (int f = 0; f < 6; ++f) {
    w.textures.push_back(periodicTexture(16, 8, 8, &rng));
    w.room.texture[f] = f;
  }
  w.finalize();
  const RigCalibration rig = eurocRig();
  const Renderer r(w, rig.stereo, 2);
  Mat3 R;
  R << Vec3(0, -1, 0), Vec3(0, 0, -1), Vec3(1, 0, 0);  // looking along +x
  const SE3 T_w_c(R, Vec3::Zero());
  cv::Mat rad;
  r.render(0, T_w_c, {}, &rad, nullptr);
  // Expected period in pixels: where the calibration projects two points 16 cm apart.
  const CameraModel& cam = rig.stereo.camera(0);
  Vec2 a, b;
  ASSERT_TRUE(cam.project(Vec3(-0.08, 0, 3), &a));
  ASSERT_TRUE(cam.project(Vec3(0.08, 0, 3), &b));
  const double expected = b.x() - a.x();
  // Autocorrelation of the central rows over lags 5 px .. 1.5 periods peaks at the period.
  const int x0 = 376 - 100, y0 = 230;
  double best = -1e30;
  int best_lag = 0;
  for (int lag = 5; lag <= 1.5 * expected; ++lag) {
    double s = 0;
    for (int y = y0; y < y0 + 20; ++y)
      for (int x = x0; x < x0 + 200; ++x) {
        const double u = rad.at<float>(y, x) - 0.5, v = rad.at<float>(y, x + lag) - 0.5;
        s -= (u - v) * (u - v);
      }
    if (s > best) {
      best = s;
      best_lag = lag;
    }
  }
  std::printf("[ measured ] period %d px, expected %.2f px (fx P / Z)\n", best_lag, expected);
  EXPECT_NEAR(best_lag, expected, 1.0);
}

TEST(Repetitive, StrengthIsTheFractionOfPeriodicFaces) {
  World none = makeWorld(SceneKind::kRoom, 5), all = none, half = none;
  const size_t n0 = none.textures.size();
  makeRepetitive(&none, 0.0, 5);
  makeRepetitive(&all, 1.0, 5);
  makeRepetitive(&half, 0.5, 5);
  EXPECT_EQ(none.textures.size(), n0);
  const size_t faces = staticFaces(&all).size();
  EXPECT_EQ(all.textures.size(), n0 + faces);
  const double frac = static_cast<double>(half.textures.size() - n0) / faces;
  EXPECT_GT(frac, 0.35);
  EXPECT_LT(frac, 0.65);
}

TEST(Textureless, LargeFacesFadeToTheirMeanSmallOnesKeepTheirTexture) {
  World w = makeWorld(SceneKind::kRoom, 6);
  const World orig = w;
  makeTextureless(&w, 1.0);
  int large = 0, small = 0;
  std::vector<FaceRef> faces = staticFaces(&w);
  std::vector<FaceRef> faces0 = staticFaces(const_cast<World*>(&orig));
  for (size_t i = 0; i < faces.size(); ++i) {
    const Texture& t = w.textures[*faces[i].texture];
    double lo, hi;
    cv::minMaxLoc(t.levels[0], &lo, &hi);
    if (faces[i].width_m * faces[i].height_m >= kTexturelessMinArea) {
      ++large;
      EXPECT_EQ(lo, hi) << i;  // uniform
      EXPECT_NEAR(lo, std::round(255.0 * orig.textures[*faces0[i].texture].mean), 0.5);
    } else {
      ++small;
      EXPECT_EQ(*faces[i].texture, *faces0[i].texture);
    }
  }
  EXPECT_GE(large, 6);  // walls, floor, ceiling
  EXPECT_GT(small, 20);
  // s = 0.5: contrast halved (texel = mean + 0.5 (texel - mean), rounded).
  World h = orig;
  makeTextureless(&h, 0.5);
  const int wall = orig.room.texture[0];
  const cv::Mat& a = orig.textures[wall].levels[0];
  const cv::Mat& b = h.textures[h.room.texture[0]].levels[0];
  const double m = 255.0 * orig.textures[wall].mean;
  for (int y = 0; y < a.rows; y += 37)
    for (int x = 0; x < a.cols; x += 41)
      EXPECT_NEAR(b.at<uint8_t>(y, x), m + 0.5 * (a.at<uint8_t>(y, x) - m), 0.51);
}

}  // namespace
}  // namespace gvio::sim
