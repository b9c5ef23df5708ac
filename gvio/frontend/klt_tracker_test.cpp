#include "gvio/frontend/klt_tracker.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <random>

#include "gvio/frontend/frontend_test_util.hpp"
#include "gvio/frontend/grid_detector.hpp"

namespace gvio {
namespace {

// Warps img by the affine map A (dst(x) = src(A^-1 x)), returns where points go.
struct Warped {
  cv::Mat img;
  cv::Mat A;  // 2x3, maps source pixels to destination pixels
};
Warped warp(const cv::Mat& img, double angle_deg, double scale, cv::Point2f shift) {
  Warped w;
  w.A = cv::getRotationMatrix2D(cv::Point2f(img.cols / 2.f, img.rows / 2.f), angle_deg, scale);
  w.A.at<double>(0, 2) += shift.x;
  w.A.at<double>(1, 2) += shift.y;
  cv::warpAffine(img, w.img, w.A, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return w;
}
cv::Point2f apply(const cv::Mat& A, const cv::Point2f& p) {
  return cv::Point2f(A.at<double>(0, 0) * p.x + A.at<double>(0, 1) * p.y + A.at<double>(0, 2),
                     A.at<double>(1, 0) * p.x + A.at<double>(1, 1) * p.y + A.at<double>(1, 2));
}

// Median error (px) and tracked fraction of detected features under a known warp.
void trackWarp(const cv::Mat& a, const Warped& w, const KltConfig& cfg, double* med_err,
               double* frac) {
  GridDetector det(DetectorConfig{});
  const auto pts = det.detect(a, {});
  const KltResult r = trackKlt(buildPyramid(a, cfg), buildPyramid(w.img, cfg), pts, nullptr, cfg);
  std::vector<double> err;
  for (size_t i = 0; i < pts.size(); ++i)
    if (r.ok[i]) err.push_back(cv::norm(r.pts[i] - apply(w.A, pts[i])));
  *med_err = test::median(err);
  *frac = double(err.size()) / pts.size();
}

TEST(TrackKlt, SubpixelAccuracyUnderKnownMotion) {
  const auto frames = test::inflightFrames();
  const Warped w = warp(frames[0].left, 1.5, 1.01, {7.3, -4.6});
  double med, frac;
  trackWarp(frames[0].left, w, KltConfig{}, &med, &frac);
  std::printf("clean warp: median error %.3f px, tracked %.1f%%\n", med, 100 * frac);
  EXPECT_LT(med, 0.3);  // quality bar: temporal median error < 0.3 px on clean data
  EXPECT_GT(frac, 0.85);
}

TEST(TrackKlt, BlurredAndDarkenedStillTrack) {
  const auto frames = test::inflightFrames();
  const Warped w = warp(frames[0].left, 1.0, 1.0, {5.2, 3.1});
  cv::Mat a_blur, b_blur, b_dark;
  cv::GaussianBlur(frames[0].left, a_blur, cv::Size(0, 0), 2.0);
  // Each case gets its own target buffer (a copied Warped shares w.img's pixels).
  Warped wb{cv::Mat(), w.A};
  cv::GaussianBlur(w.img, wb.img, cv::Size(0, 0), 2.0);
  double med, frac;
  trackWarp(a_blur, wb, KltConfig{}, &med, &frac);
  std::printf("blurred: median error %.3f px, tracked %.1f%%\n", med, 100 * frac);
  EXPECT_LT(med, 0.5);
  EXPECT_GT(frac, 0.6);
  // Low light: both images at 30% brightness (gain and quantization loss).
  cv::Mat a_dark;
  frames[0].left.convertTo(a_dark, CV_8UC1, 0.3);
  Warped wd{cv::Mat(), w.A};
  w.img.convertTo(wd.img, CV_8UC1, 0.3);
  trackWarp(a_dark, wd, KltConfig{}, &med, &frac);
  std::printf("darkened: median error %.3f px, tracked %.1f%%\n", med, 100 * frac);
  EXPECT_LT(med, 0.3);
  EXPECT_GT(frac, 0.6);
  // A brightness change between the frames (gain 0.6, offset +20): plain LK has no gain
  // term and loses most tracks; brightness normalization restores them.
  wd.img = cv::Mat();
  w.img.convertTo(wd.img, CV_8UC1, 0.6, 20);
  KltConfig normalized;
  normalized.normalize_brightness = true;
  double med_plain, frac_plain;
  trackWarp(frames[0].left, wd, KltConfig{}, &med_plain, &frac_plain);
  trackWarp(frames[0].left, wd, normalized, &med, &frac);
  std::printf("gain 0.6 + 20 between frames: tracked %.1f%% (median %.3f px), %.1f%% without "
              "normalization\n", 100 * frac, med, 100 * frac_plain);
  EXPECT_LT(med, 0.3);
  EXPECT_GT(frac, 0.6);
  EXPECT_LT(frac_plain, frac - 0.3);
}

TEST(TrackKlt, WideWindowRetryRescuesWhatTheSmallWindowLoses) {
  const auto frames = test::inflightFrames();
  // A large, rotating, blurred motion: hard for the small default window.
  Warped w = warp(frames[0].left, 4.0, 1.03, {23.0, -17.0});
  cv::GaussianBlur(w.img, w.img, cv::Size(0, 0), 1.2);
  KltConfig small;
  small.retry_win_px = 0;
  KltConfig cascade;  // defaults: 8 px, retried with 21 px
  ASSERT_GT(cascade.retry_win_px, cascade.win_px);
  KltConfig wide = small;
  wide.win_px = cascade.retry_win_px;
  double med_s, frac_s, med_c, frac_c, med_w, frac_w;
  trackWarp(frames[0].left, w, small, &med_s, &frac_s);
  trackWarp(frames[0].left, w, cascade, &med_c, &frac_c);
  trackWarp(frames[0].left, w, wide, &med_w, &frac_w);
  std::printf("%d px: %.1f%% (median %.3f px); %d px + %d px retry: %.1f%% (%.3f px); %d px: "
              "%.1f%% (%.3f px)\n",
              small.win_px, 100 * frac_s, med_s, cascade.win_px, cascade.retry_win_px,
              100 * frac_c, med_c, wide.win_px, 100 * frac_w, med_w);
  EXPECT_GT(frac_c, frac_s + 0.05);  // the retry rescues points
  EXPECT_GE(frac_c, frac_w - 0.01);  // and keeps at least what the wide window alone keeps
  EXPECT_LT(med_c, 0.3);
}

TEST(TrackKlt, ForwardBackwardCheckDropsOccludedPoints) {
  const auto frames = test::inflightFrames();
  Warped w = warp(frames[0].left, 0.0, 1.0, {3.0, 2.0});
  // Occlude the left half of the target with unrelated noise.
  cv::Mat noise(w.img.rows, w.img.cols / 2, CV_8UC1);
  cv::randu(noise, 0, 255);
  noise.copyTo(w.img(cv::Rect(0, 0, w.img.cols / 2, w.img.rows)));
  GridDetector det(DetectorConfig{});
  const auto pts = det.detect(frames[0].left, {});
  KltConfig cfg;
  const KltResult r =
      trackKlt(buildPyramid(frames[0].left, cfg), buildPyramid(w.img, cfg), pts, nullptr, cfg);
  int occl = 0, occl_ok = 0, clear = 0, clear_ok = 0, wrong_ok = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].x < w.img.cols / 2 - 30) {
      ++occl;
      occl_ok += r.ok[i];
    } else if (pts[i].x > w.img.cols / 2 + 30) {
      ++clear;
      clear_ok += r.ok[i];
      if (r.ok[i] && cv::norm(r.pts[i] - apply(w.A, pts[i])) > 1.0) ++wrong_ok;
    }
  }
  EXPECT_LT(double(occl_ok) / occl, 0.1);
  EXPECT_GT(double(clear_ok) / clear, 0.85);
  EXPECT_LE(wrong_ok, 2);
}

TEST(PredictRotated, MatchesProjectionOfTheRotatedRay) {
  const CameraModel& cam = test::eurocStereo().camera(0);
  const Mat3 R = so3::exp(Vec3(0.02, -0.05, 0.03));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(60, 690), v(60, 420);
  for (int i = 0; i < 100; ++i) {
    const Vec2 uv(u(rng), v(rng));
    Vec2 same;
    ASSERT_TRUE(predictRotated(cam, Mat3::Identity(), uv, &same));
    EXPECT_NEAR((same - uv).norm(), 0.0, 1e-6);
    Vec3 z;
    ASSERT_TRUE(cam.unproject(uv, &z));
    Vec2 expect, got;
    ASSERT_TRUE(cam.project(R * (3.7 * z), &expect));  // any depth: rotation only
    ASSERT_TRUE(predictRotated(cam, R, uv, &got));
    EXPECT_NEAR((got - expect).norm(), 0.0, 1e-6);
  }
}

TEST(PredictRotated, PriorRecoversALargeRotation) {
  // Pure rotation of an undistorted camera is the homography K R K^-1. A 6 degree yaw moves
  // points ~50 px, beyond a 1-level pyramid; the rotation prior brings them back in reach.
  const auto frames = test::inflightFrames();
  const PinholeRadtan cam(752, 480, {458.654, 457.296, 367.215, 248.375}, {});
  const Mat3 R = so3::exp(Vec3(0.0, 6.0 * M_PI / 180.0, 0.01));
  Eigen::Matrix3d K;
  K << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1;
  const Eigen::Matrix3d H = K * R * K.inverse();
  cv::Mat Hcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
  cv::Mat b;
  cv::warpPerspective(frames[0].left, b, Hcv, frames[0].left.size(), cv::INTER_LINEAR,
                      cv::BORDER_REFLECT);
  KltConfig cfg;
  cfg.pyr_levels = 1;
  GridDetector det(DetectorConfig{});
  std::vector<cv::Point2f> pts, init;
  for (const auto& p : det.detect(frames[0].left, {})) {
    Vec2 g;
    if (!predictRotated(cam, R, Vec2(p.x, p.y), &g) || !cam.inImage(g, 20)) continue;
    pts.push_back(p);
    init.push_back(cv::Point2f(g.x(), g.y()));
  }
  const Pyramid pa = buildPyramid(frames[0].left, cfg), pb = buildPyramid(b, cfg);
  auto count_good = [&](const KltResult& r) {
    int good = 0;
    for (size_t i = 0; i < pts.size(); ++i)
      good += r.ok[i] && cv::norm(r.pts[i] - init[i]) < 0.5;
    return double(good) / pts.size();
  };
  const double without = count_good(trackKlt(pa, pb, pts, nullptr, cfg));
  const double with = count_good(trackKlt(pa, pb, pts, &init, cfg));
  std::printf("6 deg rotation, 1 pyramid level: %.1f%% tracked without prior, %.1f%% with\n",
              100 * without, 100 * with);
  EXPECT_LT(without, 0.2);
  EXPECT_GT(with, 0.8);
}

}  // namespace
}  // namespace gvio
