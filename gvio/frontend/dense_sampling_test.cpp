#include "gvio/frontend/dense_sampling.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <random>

namespace gvio {
namespace {

// An affine two-channel field: bilinear interpolation reproduces it exactly (eq. 4).
cv::Mat affineField(int w, int h) {
  cv::Mat m(h, w, CV_32FC2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<cv::Vec2f>(y, x) = cv::Vec2f(1.5f + 0.25f * x - 0.5f * y, -3.0f + 0.125f * y + 0.1f * x);
  return m;
}

TEST(SampleBilinear, ReproducesAffineFieldAtSubpixelPoints) {
  const cv::Mat m = affineField(40, 30);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ux(0.0, 39.0), uy(0.0, 29.0);
  for (int i = 0; i < 500; ++i) {
    const Vec2 uv(ux(rng), uy(rng));
    double out[2];
    ASSERT_TRUE(sampleBilinear(m, uv, out));
    EXPECT_NEAR(out[0], 1.5 + 0.25 * uv.x() - 0.5 * uv.y(), 1e-4);
    EXPECT_NEAR(out[1], -3.0 + 0.125 * uv.y() + 0.1 * uv.x(), 1e-4);
  }
}

TEST(SampleBilinear, WeightsOfTheFourNeighbours) {
  cv::Mat m = cv::Mat::zeros(4, 4, CV_32FC1);
  m.at<float>(1, 1) = 4.0f;  // only one non-zero node
  double v = 0;
  ASSERT_TRUE(sampleBilinear(m, Vec2(1.0, 1.0), &v));
  EXPECT_DOUBLE_EQ(v, 4.0);
  ASSERT_TRUE(sampleBilinear(m, Vec2(1.25, 1.5), &v));
  EXPECT_NEAR(v, 4.0 * 0.75 * 0.5, 1e-12);
  ASSERT_TRUE(sampleBilinear(m, Vec2(0.5, 0.5), &v));
  EXPECT_NEAR(v, 1.0, 1e-12);
}

TEST(SampleBilinear, BordersAndOutside) {
  const cv::Mat m = affineField(10, 8);
  double out[2];
  EXPECT_TRUE(sampleBilinear(m, Vec2(9.0, 7.0), out));  // last pixel is inside
  EXPECT_NEAR(out[0], 1.5 + 0.25 * 9 - 0.5 * 7, 1e-5);
  EXPECT_FALSE(sampleBilinear(m, Vec2(9.01, 3.0), out));
  EXPECT_FALSE(sampleBilinear(m, Vec2(-0.01, 3.0), out));
  EXPECT_FALSE(sampleBilinear(m, Vec2(2.0, std::nan("")), out));
  EXPECT_THROW(sampleBilinear(cv::Mat::zeros(3, 3, CV_8UC1), Vec2(1, 1), out),
               std::invalid_argument);
}

TEST(NormalizeMinMax, MapsToUnitRange) {
  cv::Mat s(20, 30, CV_32FC1);
  cv::randu(s, 2.0, 7.0);
  s.at<float>(3, 4) = 2.0f;
  s.at<float>(5, 6) = 7.0f;
  const cv::Mat n = normalizeMinMax(s, 1e-6);
  double lo, hi;
  cv::minMaxLoc(n, &lo, &hi);
  EXPECT_NEAR(lo, 0.0, 1e-6);
  EXPECT_NEAR(hi, 5.0 / (5.0 + 1e-6), 1e-6);
  EXPECT_NEAR(n.at<float>(0, 0), (s.at<float>(0, 0) - 2.0) / 5.0, 1e-5);
}

TEST(NormalizeMinMax, ConstantMapIsZeroAndFinite) {
  const cv::Mat s(5, 5, CV_32FC1, cv::Scalar(3.0));
  const cv::Mat n = normalizeMinMax(s, 1e-6);
  EXPECT_EQ(cv::countNonZero(n), 0);
  EXPECT_TRUE(cv::checkRange(n));
}

TEST(ForwardBackwardError, ConsistentAndInconsistentFlows) {
  const cv::Mat f(20, 30, CV_32FC2, cv::Scalar(3.0, 1.0));
  const cv::Mat b(20, 30, CV_32FC2, cv::Scalar(-3.0, -1.0));
  const cv::Mat bad(20, 30, CV_32FC2, cv::Scalar(-2.0, -1.0));
  const cv::Mat e = forwardBackwardError(f, b, 8.0);
  EXPECT_NEAR(e.at<float>(10, 10), 0.0, 1e-6);
  EXPECT_FLOAT_EQ(e.at<float>(10, 28), 8.0f);  // 28 + 3 leaves the image: capped
  EXPECT_FLOAT_EQ(e.at<float>(19, 5), 8.0f);   // 19 + 1 leaves the image
  const cv::Mat e2 = forwardBackwardError(f, bad, 8.0);
  EXPECT_NEAR(e2.at<float>(10, 10), 1.0, 1e-6);
  const cv::Mat e3 = forwardBackwardError(f, bad, 0.5);
  EXPECT_FLOAT_EQ(e3.at<float>(10, 10), 0.5f);  // clamped
}

// At sub-pixel targets, near and beyond the borders and for a NaN flow, the error equals
// |f(x) + b(x + f(x))| with b sampled by sampleBilinear (the definition), to float rounding.
TEST(ForwardBackwardError, MatchesBilinearSamplingOfTheBackwardFlow) {
  const int w = 37, h = 23;
  cv::Mat f(h, w, CV_32FC2), b(h, w, CV_32FC2);
  cv::RNG rng(3);
  rng.fill(f, cv::RNG::UNIFORM, -4.0, 4.0);
  rng.fill(b, cv::RNG::UNIFORM, -4.0, 4.0);
  f.at<cv::Vec2f>(5, 5) = cv::Vec2f(std::nanf(""), 0.0f);
  f.at<cv::Vec2f>(6, 6) = cv::Vec2f(w - 1 - 6, h - 1 - 6);  // exactly the last pixel
  const double cap = 5.0;
  const cv::Mat e = forwardBackwardError(f, b, cap);
  int inside = 0, capped = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const cv::Vec2f v = f.at<cv::Vec2f>(y, x);
      double s[2];
      double ref = cap;
      if (sampleBilinear(b, Vec2(x + v[0], y + v[1]), s)) {
        ref = std::min(cap, std::hypot(v[0] + s[0], v[1] + s[1]));
        ++inside;
      } else {
        ++capped;
      }
      ASSERT_NEAR(e.at<float>(y, x), ref, 1e-4) << x << ", " << y;
    }
  }
  EXPECT_GT(inside, w * h / 2);
  EXPECT_GT(capped, 10);
  EXPECT_FLOAT_EQ(e.at<float>(5, 5), static_cast<float>(cap));  // NaN flow
}

TEST(SampleDenseMatches, FlowAndUncertaintyAtFeatures) {
  const cv::Mat flow = affineField(40, 30);
  cv::Mat sigma(30, 40, CV_32FC1);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) sigma.at<float>(y, x) = x / 39.0f;
  const std::vector<Vec2> uv = {{10.5, 12.25}, {39.5, 3.0}, {0.0, 0.0}, {35.0, 20.0}};
  std::vector<Vec2> out;
  std::vector<double> unc;
  std::vector<uint8_t> valid;
  sampleDenseMatches(flow, sigma, uv, &out, &unc, &valid);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_TRUE(valid[0]);
  EXPECT_NEAR(out[0].x(), 10.5 + 1.5 + 0.25 * 10.5 - 0.5 * 12.25, 1e-4);
  EXPECT_NEAR(out[0].y(), 12.25 - 3.0 + 0.125 * 12.25 + 0.1 * 10.5, 1e-4);
  EXPECT_NEAR(unc[0], 10.5 / 39.0, 1e-5);
  EXPECT_FALSE(valid[1]);  // feature outside the map
  EXPECT_FALSE(valid[2]);  // target (1.5, -3) leaves the image
  EXPECT_TRUE(valid[3]);
  sampleDenseMatches(flow, cv::Mat(), uv, &out, &unc, &valid);
  EXPECT_EQ(unc[0], -1.0);  // no uncertainty map: "none"
}

}  // namespace
}  // namespace gvio
