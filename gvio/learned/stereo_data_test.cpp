// Stereo flow truth (disparity, occlusion, out-of-view), the augmentations and the lazy
// dataset on a short simulated sequence.
#include "gvio/frontend/frontend_config.hpp"
#include "gvio/learned/searaft_flow.hpp"
#include "gvio/learned/stereo_data.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>

#include "gvio/sim/simulator.hpp"

namespace gvio::searaft {
namespace {

namespace fs = std::filesystem;

// Pinhole f = 100, 160x120; the right camera 0.1 m to the right: disparity 10 / z px.
StereoCalibration testRig() {
  auto cam = [] {
    return std::make_shared<PinholeRadtan>(160, 120, std::vector<double>{100, 100, 80, 60},
                                           std::vector<double>{});
  };
  return StereoCalibration(cam(), cam(), SE3(), SE3(Mat3::Identity(), Vec3(0.1, 0, 0)));
}

// Background at z = 5 (2 px), a box at z = 1 (10 px) over columns 60-99, rows 40-79.
cv::Mat boxDepth() {
  cv::Mat d(120, 160, CV_32F, cv::Scalar(5.0f));
  d(cv::Rect(60, 40, 40, 40)).setTo(1.0f);
  return d;
}

TEST(StereoTruth, DisparityOcclusionAndOutOfView) {
  const StereoTruth t = stereoFlowTruth(boxDepth(), testRig());
  auto u = [&](int x, int y) { return t.flow.at<cv::Vec2f>(y, x)[0]; };
  auto ok = [&](int x, int y) { return t.valid.at<uint8_t>(y, x) == 1; };
  EXPECT_NEAR(u(10, 10), -2.0f, 1e-4);
  EXPECT_NEAR(u(70, 50), -10.0f, 1e-4);
  EXPECT_NEAR(t.flow.at<cv::Vec2f>(50, 70)[1], 0.0f, 1e-4);
  EXPECT_TRUE(ok(70, 50));
  // The box lands on right columns 50-89: background columns 52-59 of its rows are hidden.
  int hidden = 0;
  for (int x = 10; x < 160; ++x) hidden += !ok(x, 50);
  EXPECT_EQ(hidden, 8);
  EXPECT_FALSE(ok(52, 50));
  EXPECT_FALSE(ok(59, 50));
  EXPECT_TRUE(ok(51, 50));
  EXPECT_TRUE(ok(55, 30));  // above the box: visible
  // Column 0-1 map left of the right image (-2, -1): out of view.
  EXPECT_FALSE(ok(0, 10));
  EXPECT_TRUE(ok(5, 10));
  // No depth (sky), no truth.
  cv::Mat d = boxDepth();
  d.at<float>(10, 30) = 0.0f;
  EXPECT_EQ(stereoFlowTruth(d, testRig()).valid.at<uint8_t>(10, 30), 0);
}

TEST(StereoAugment, IdentityCropAndPhotometricChanges) {
  const StereoTruth t = stereoFlowTruth(boxDepth(), testRig());
  cv::Mat left(120, 160, CV_8U), right(120, 160, CV_8U);
  cv::randu(left, 20, 150);
  left.copyTo(right);
  AugmentOptions o;
  o.crop_h = 120, o.crop_w = 160;
  o.photo_prob = 0, o.noise_max = 0, o.eraser_prob = 0;
  std::mt19937_64 rng(1);
  StereoSample s = augment(left, right, t, o, rng);
  cv::Mat lf;
  left.convertTo(lf, CV_32F);
  const at::Tensor ref = at::from_blob(lf.data, {120, 160}, at::kFloat);
  EXPECT_TRUE(at::equal(s.img1[2], ref));
  EXPECT_FLOAT_EQ(s.flow[0][50][70].item<float>(), -10.0f);
  EXPECT_EQ(s.valid.sum().item<double>(), cv::countNonZero(t.valid));
  // Gain only, symmetric: both images scaled by the same factor, within [0.6, 1.4].
  o.photo_prob = 1, o.contrast = 0, o.gamma = 0, o.asymmetric_prob = 0;
  s = augment(left, right, t, o, rng);
  const double g1 = (s.img1 / ref).mean().item<double>(), g2 = (s.img2 / ref).mean().item<double>();
  EXPECT_NEAR(g1, g2, 1e-5);
  EXPECT_GT(std::abs(g1 - 1.0), 1e-3);
  EXPECT_LE(std::abs(g1 - 1.0), 0.4 + 1e-5);
  // Asymmetric: independent gains.
  o.asymmetric_prob = 1;
  s = augment(left, right, t, o, rng);
  EXPECT_GT(std::abs((s.img1 / ref).mean().item<double>() - (s.img2 / ref).mean().item<double>()),
            1e-4);
  // A smaller crop: shapes, and the same draw for the same generator state.
  o.crop_h = 64, o.crop_w = 96;
  std::mt19937_64 r1(5), r2(5);
  const StereoSample c1 = augment(left, right, t, o, r1), c2 = augment(left, right, t, o, r2);
  EXPECT_EQ(c1.img1.sizes(), (std::vector<int64_t>{3, 64, 96}));
  EXPECT_TRUE(at::equal(c1.img2, c2.img2));
  o.crop_w = 200;
  EXPECT_THROW(augment(left, right, t, o, r1), std::invalid_argument);
}

// On a simulated noise-free sequence, the truth warps the right image onto the left one.
TEST(StereoDataset, TruthWarpsTheRightImageOntoTheLeft) {
  const fs::path dir =
      fs::temp_directory_path() / ("gvio_stereo_data_" + std::to_string(::getpid()));
  sim::SimOptions so;
  so.out_dir = dir.string();
  so.duration_s = 0.15;
  so.standstill_s = 0.0;
  so.noise_free = true;
  so.truth = true;
  so.seed = 4;
  sim::simulate(so);
  const StereoDataset data({dir.string()});
  ASSERT_GE(data.numFrames(), 2u);
  cv::Mat l, r;
  StereoTruth t;
  data.load(0, 1, &l, &r, &t);
  cv::Mat map(t.flow.size(), CV_32FC2), shifted(t.flow.size(), CV_32FC2);
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) {
      const cv::Vec2f f = t.flow.at<cv::Vec2f>(y, x);
      map.at<cv::Vec2f>(y, x) = cv::Vec2f(x + f[0], y + f[1]);
      shifted.at<cv::Vec2f>(y, x) = cv::Vec2f(x + f[0] + 3, y + f[1]);
    }
  cv::Mat warped, off;
  cv::remap(r, warped, map, cv::noArray(), cv::INTER_LINEAR);
  cv::remap(r, off, shifted, cv::noArray(), cv::INTER_LINEAR);
  cv::Mat e1, e2;
  cv::absdiff(warped, l, e1);
  cv::absdiff(off, l, e2);
  const double m1 = cv::mean(e1, t.valid)[0], m2 = cv::mean(e2, t.valid)[0];
  std::printf("valid %.2f, photometric error %.2f (truth) vs %.2f (3 px off)\n",
              cv::countNonZero(t.valid) / double(t.valid.total()), m1, m2);
  EXPECT_GT(cv::countNonZero(t.valid), static_cast<int>(t.valid.total() / 2));
  EXPECT_LT(m1, 0.5 * m2);
  // The shipped model (the default searaft.weights, found from the checkout, run as XS by
  // its metadata) on this unseen pair: far better than no motion.
  const SearaftConfig def;
  FlowEngine engine(def.weights, def.model, FlowOptions{});
  EXPECT_EQ(engine.network().config().name, "XS");
  const FlowResult fr = engine.compute(l, r);
  double e_net = 0, e_zero = 0;
  int n = 0;
  for (int y = 0; y < l.rows; ++y)
    for (int x = 0; x < l.cols; ++x) {
      if (!t.valid.at<uint8_t>(y, x)) continue;
      const cv::Vec2f g = t.flow.at<cv::Vec2f>(y, x), f = fr.flow.at<cv::Vec2f>(y, x);
      e_net += std::hypot(f[0] - g[0], f[1] - g[1]);
      e_zero += std::hypot(g[0], g[1]);
      ++n;
    }
  std::printf("shipped model EPE %.2f px, zero flow %.2f px\n", e_net / n, e_zero / n);
  EXPECT_LT(e_net, 0.5 * e_zero);
  // A batch: stacked, the crop size, finite flow.
  AugmentOptions o;
  o.crop_h = 128, o.crop_w = 160;
  std::mt19937_64 rng(2);
  const StereoSample b = data.batch(2, o, rng);
  EXPECT_EQ(b.img1.sizes(), (std::vector<int64_t>{2, 3, 128, 160}));
  EXPECT_EQ(b.valid.sizes(), (std::vector<int64_t>{2, 128, 160}));
  EXPECT_TRUE(at::isfinite(b.flow).all().item<bool>());
  EXPECT_THROW(StereoDataset({(dir / "nothing").string()}), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gvio::searaft
