#include "gvio/frontend/lucas_kanade.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>

#include "gvio/frontend/frontend_test_util.hpp"
#include "gvio/frontend/grid_detector.hpp"

namespace gvio {
namespace {

std::vector<cv::Mat> pyramid(const cv::Mat& img, int pad, int levels = 3, bool deriv = true) {
  std::vector<cv::Mat> p;
  cv::buildOpticalFlowPyramid(img, p, cv::Size(pad, pad), levels, deriv);
  return p;
}

// A real image shifted by a known sub-pixel translation (bilinear warp).
cv::Mat shifted(const cv::Mat& img, float dx, float dy) {
  const cv::Mat A = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::Mat out;
  cv::warpAffine(img, out, A, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

struct LkRun {
  std::vector<cv::Point2f> pts;
  std::vector<uint8_t> st;
};

LkRun runGvio(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b,
            const std::vector<cv::Point2f>& p0, LkParams prm) {
  LkRun r;
  lucasKanadePyr(a, b, p0, &r.pts, &r.st, prm);
  return r;
}

// Every kernel recovers a known shift of a real EuRoC image to a few hundredths of a pixel,
// for the temporal window (9 px) and the wide retry / stereo window (21 px).
TEST(LucasKanade, RecoversAKnownSubpixelShiftWithEveryKernel) {
  const cv::Mat a = test::inflightFrames()[0].left;
  const float dx = 6.37f, dy = -3.81f;
  const cv::Mat b = shifted(a, dx, dy);
  const auto pts = GridDetector(DetectorConfig{}).detect(a, {});
  ASSERT_GT(pts.size(), 300u);
  for (int win : {9, 17, 21}) {  // 9, 17: the AVX2 gathered-column path
    const auto pa = pyramid(a, lkPaddingFor(21)), pb = pyramid(b, lkPaddingFor(21));
    for (LkKernel k : {LkKernel::kPortable, LkKernel::kAvx2, LkKernel::kAvx512}) {
      if (!lkKernelAvailable(k)) continue;
      LkParams prm;
      prm.win_px = win, prm.kernel = k;
      const LkRun r = runGvio(pa, pb, pts, prm);
      std::vector<double> err;
      for (size_t i = 0; i < pts.size(); ++i) {
        const cv::Point2f& p = pts[i];
        // Away from the reflected border, where the shift is not a shift.
        if (p.x < 30 || p.y < 30 || p.x > a.cols - 30 || p.y > a.rows - 30) continue;
        if (r.st[i]) err.push_back(std::hypot(r.pts[i].x - p.x - dx, r.pts[i].y - p.y - dy));
      }
      const double med = test::median(err);
      std::printf("win %d kernel %d: median error %.4f px, %zu tracked\n", win,
                  static_cast<int>(k), med, err.size());
      EXPECT_LT(med, 0.05);
      EXPECT_GT(err.size(), pts.size() * 8 / 10);
    }
  }
}

// Gain compensation: a known shift under a 0.6x brightness gain (an auto-exposure step down;
// darker, so nothing saturates) is recovered by every kernel to a few hundredths of a pixel,
// where the plain kernel loses almost every point; on equal brightness it stays as accurate.
TEST(LucasKanade, GainCompensationRecoversAShiftUnderAGainStep) {
  const cv::Mat a = test::inflightFrames()[0].left;
  const float dx = 4.21f, dy = 2.73f, gain = 0.6f;
  cv::Mat b;
  shifted(a, dx, dy).convertTo(b, CV_8UC1, gain);
  const auto pts = GridDetector(DetectorConfig{}).detect(a, {});
  const auto pa = pyramid(a, lkPaddingFor(21), 3, false), pb = pyramid(b, lkPaddingFor(21), 3, false);
  const auto pb1 = pyramid(shifted(a, dx, dy), lkPaddingFor(21), 3, false);
  auto errors = [&](const std::vector<cv::Mat>& to, LkParams prm, size_t* tracked) {
    const LkRun r = runGvio(pa, to, pts, prm);
    std::vector<double> err;
    *tracked = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      const cv::Point2f& p = pts[i];
      if (p.x < 30 || p.y < 30 || p.x > a.cols - 30 || p.y > a.rows - 30) continue;
      if (!r.st[i]) continue;
      ++*tracked;
      err.push_back(std::hypot(r.pts[i].x - p.x - dx, r.pts[i].y - p.y - dy));
    }
    return err;
  };
  for (int win : {9, 21}) {
    for (LkKernel k : {LkKernel::kPortable, LkKernel::kAvx2, LkKernel::kAvx512}) {
      if (!lkKernelAvailable(k)) continue;
      LkParams prm;
      prm.win_px = win, prm.kernel = k;
      size_t n_plain = 0, n_comp = 0, n_same = 0;
      const auto plain = errors(pb, prm, &n_plain);
      prm.gain_compensation = true;
      const auto comp = errors(pb, prm, &n_comp);
      const auto same = errors(pb1, prm, &n_same);
      auto within = [](const std::vector<double>& e, double px) {
        return std::count_if(e.begin(), e.end(), [px](double v) { return v < px; });
      };
      std::printf("win %d kernel %d: within 0.1 px plain %ld, compensated %ld of %zu; median %.4f / %.4f\n",
                  win, static_cast<int>(k), within(plain, 0.1), within(comp, 0.1), pts.size(),
                  test::median(plain), test::median(comp));
      EXPECT_LT(test::median(comp), 0.06);
      EXPECT_LT(test::median(same), 0.06);  // no gain: the compensated kernel is still exact
      EXPECT_GT(within(comp, 0.1), within(plain, 0.1) * 11 / 10);
      EXPECT_GT(test::median(plain), 2 * test::median(comp));
    }
  }
}

// The SIMD kernels compute what the portable one does (float rounding apart), and all agree
// with OpenCV's fixed-point calcOpticalFlowPyrLK on consecutive real in-flight frames.
TEST(LucasKanade, KernelsAgreeWithEachOtherAndWithOpenCv) {
  const auto frames = test::inflightFrames();
  const cv::Mat& a = frames[0].left;
  const cv::Mat& b = frames[1].left;
  const auto pts = GridDetector(DetectorConfig{}).detect(a, {});
  // 9 px: one 16-lane AVX-512 chunk a row; 21 px: 16 + an 8-lane tail; 8 px: the tail alone.
  for (int win : {9, 21, 8}) {
    const auto pa = pyramid(a, lkPaddingFor(win)), pb = pyramid(b, lkPaddingFor(win));
    LkParams prm;
    prm.win_px = win;
    prm.kernel = LkKernel::kPortable;
    const LkRun ref = runGvio(pa, pb, pts, prm);
    std::vector<cv::Point2f> cvp;
    std::vector<uint8_t> cvst;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(pa, pb, pts, cvp, cvst, err, cv::Size(win, win), 3,
                             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.03),
                             0, 1e-4);
    int tested = 0;
    for (LkKernel k : {LkKernel::kPortable, LkKernel::kAvx2, LkKernel::kAvx512}) {
      if (!lkKernelAvailable(k)) continue;
      ++tested;
      prm.kernel = k;
      const LkRun r = runGvio(pa, pb, pts, prm);
      size_t both = 0, same_status = 0, cv_ok = 0;
      std::vector<double> d_ref, d_cv;
      for (size_t i = 0; i < pts.size(); ++i) {
        same_status += r.st[i] == ref.st[i];
        if (r.st[i] && ref.st[i]) d_ref.push_back(cv::norm(r.pts[i] - ref.pts[i]));
        cv_ok += cvst[i] != 0;
        if (r.st[i] && cvst[i]) {
          ++both;
          d_cv.push_back(cv::norm(r.pts[i] - cvp[i]));
        }
      }
      std::sort(d_ref.begin(), d_ref.end());
      std::sort(d_cv.begin(), d_cv.end());
      const double p90_cv = d_cv[d_cv.size() * 9 / 10];
      std::printf("win %d kernel %d vs portable: p99 %.2e px, status agrees %zu/%zu; vs OpenCV: "
                  "median %.4f, p90 %.4f px, both ok %zu of %zu (OpenCV ok %zu)\n",
                  win, static_cast<int>(k), d_ref[d_ref.size() * 99 / 100], same_status,
                  pts.size(), test::median(d_cv), p90_cv, both, pts.size(), cv_ok);
      EXPECT_GE(same_status, pts.size() - 2);
      EXPECT_LT(d_ref[d_ref.size() * 99 / 100], 1e-3);
      EXPECT_LT(test::median(d_cv), 0.02);
      EXPECT_LT(p90_cv, 0.1);
      EXPECT_GE(both, cv_ok * 97 / 100);
    }
    EXPECT_GE(tested, 1);
    EXPECT_TRUE(lkKernelAvailable(lkKernelFor(win)));
  }
}

// The kernel takes its gradients from the images: OpenCV's pyramid format with derivative
// images (which it skips) and without them give the same tracks, and the level count is read
// from either format.
TEST(LucasKanade, PyramidsWithAndWithoutDerivativesTrackTheSame) {
  const auto frames = test::inflightFrames();
  const auto pts = GridDetector(DetectorConfig{}).detect(frames[0].left, {});
  const int pad = lkPaddingFor(9);
  const auto da = pyramid(frames[0].left, pad), db = pyramid(frames[1].left, pad);
  const auto ia = pyramid(frames[0].left, pad, 3, false), ib = pyramid(frames[1].left, pad, 3, false);
  ASSERT_EQ(da.size(), 8u);
  ASSERT_EQ(ia.size(), 4u);
  EXPECT_EQ(lkPyramidLevels(da), 4);
  EXPECT_EQ(lkPyramidLevels(ia), 4);
  EXPECT_TRUE(lkPyramidFits(ia, 9));
  const LkRun with = runGvio(da, db, pts, LkParams{});
  const LkRun without = runGvio(ia, ib, pts, LkParams{});
  size_t ok = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(with.st[i], without.st[i]);
    EXPECT_EQ(with.pts[i], without.pts[i]);
    ok += with.st[i];
  }
  EXPECT_GT(ok, pts.size() * 9 / 10);
}

// A pyramid whose padded levels live in buffers of exactly their size (OpenCV's allocator
// leaves slack after each image, where an over-read would go unnoticed): a read past a
// level's last padded row ends outside its heap block, which the debug-asan preset reports.
struct ExactPyramid {
  std::vector<std::vector<uint8_t>> store;
  std::vector<cv::Mat> levels;
};
ExactPyramid exactCopy(const std::vector<cv::Mat>& pyr) {
  ExactPyramid e;
  for (const cv::Mat& m : pyr) {
    cv::Size whole;
    cv::Point ofs;
    m.locateROI(whole, ofs);
    cv::Mat full = m;
    full.adjustROI(ofs.y, whole.height - m.rows - ofs.y, ofs.x, whole.width - m.cols - ofs.x);
    e.store.emplace_back(full.total() * full.elemSize());
    cv::Mat copy(full.size(), full.type(), e.store.back().data());
    full.copyTo(copy);
    e.levels.push_back(copy(cv::Rect(ofs.x, ofs.y, m.cols, m.rows)));
  }
  return e;
}

// Windows at the extreme positions the kernel accepts (top-left corner W px outside the
// image, or on its last pixel), on pyramids padded exactly lkPaddingFor(W) and stored
// without slack: every read stays inside the buffers.
TEST(LucasKanade, ExtremeWindowPositionsStayInsideTheBuffers) {
  const cv::Mat img = test::inflightFrames()[0].left;
  for (int win : {8, 9, 14, 15, 17, 21, 30}) {
    const ExactPyramid pa = exactCopy(pyramid(img, lkPaddingFor(win), 2, false));
    ASSERT_TRUE(lkPyramidFits(pa.levels, win));
    const float half = (win - 1) * 0.5f, x_hi = img.cols - 1 + half + 0.3f,
                y_hi = img.rows - 1 + half + 0.3f, lo = -win + half + 0.3f;
    const std::vector<cv::Point2f> pts{{lo, lo}, {x_hi, lo}, {lo, y_hi}, {x_hi, y_hi}, {100, 100}};
    for (LkKernel k : {LkKernel::kPortable, LkKernel::kAvx2, LkKernel::kAvx512}) {
      if (!lkKernelAvailable(k)) continue;
      LkParams prm;
      prm.win_px = win, prm.kernel = k, prm.max_level = 2, prm.use_initial = true;
      LkRun r;
      r.pts = pts;  // start the target windows at the same extremes
      lucasKanadePyr(pa.levels, pa.levels, pts, &r.pts, &r.st, prm);
      ASSERT_EQ(r.st.size(), pts.size());
      EXPECT_EQ(r.st[4], 1) << "win " << win << " kernel " << static_cast<int>(k);
      EXPECT_NEAR(r.pts[4].x, 100, 1e-3);
    }
  }
}

// Status: a textureless window fails the eigenvalue test, a point outside the image fails,
// and an under-padded pyramid is refused rather than read out of bounds.
TEST(LucasKanade, RejectsFlatWindowsPointsOutsideAndShortPadding) {
  cv::Mat flat(200, 240, CV_8UC1, cv::Scalar(90));
  cv::rectangle(flat, cv::Rect(120, 0, 120, 200), cv::Scalar(200), cv::FILLED);  // one edge
  cv::Mat textured = flat.clone();
  cv::randu(textured(cv::Rect(20, 20, 60, 60)), 0, 255);
  const auto p = pyramid(textured, 16, 2);
  const std::vector<cv::Point2f> pts{{50, 50}, {60, 150}, {-400, 50}};
  for (LkKernel k : {LkKernel::kPortable, LkKernel::kAvx2, LkKernel::kAvx512}) {
    if (!lkKernelAvailable(k)) continue;
    LkParams prm;
    prm.kernel = k, prm.max_level = 2;
    const LkRun r = runGvio(p, p, pts, prm);
    EXPECT_EQ(r.st[0], 1);  // textured: tracks (onto itself)
    EXPECT_NEAR(r.pts[0].x, 50, 1e-3);
    EXPECT_EQ(r.st[1], 0);  // flat region
    EXPECT_EQ(r.st[2], 0);  // outside
  }
  LkParams wide;
  wide.win_px = 21;  // needs 21 (portable) / 24 (AVX2) / 32 (AVX-512) of padding; 16 here
  std::vector<cv::Point2f> out;
  std::vector<uint8_t> st;
  EXPECT_FALSE(lkPyramidFits(p, 21));
  EXPECT_THROW(lucasKanadePyr(p, p, pts, &out, &st, wide), std::invalid_argument);
}

}  // namespace
}  // namespace gvio
