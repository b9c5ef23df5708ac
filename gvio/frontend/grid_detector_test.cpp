#include "gvio/frontend/grid_detector.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "gvio/frontend/frontend_test_util.hpp"

namespace gvio {
namespace {

// Fraction of the grid's cells (those fully inside the detection border) with a feature.
double coverage(const GridDetector& det, const DetectorConfig& cfg, const cv::Size& size,
                const std::vector<cv::Point2f>& pts, std::vector<int>* per_cell = nullptr) {
  std::vector<int> count(det.gridCols() * det.gridRows(), 0);
  for (const auto& p : pts) ++count[int(p.y) / cfg.cell_px * det.gridCols() + int(p.x) / cfg.cell_px];
  int cells = 0, covered = 0;
  for (int r = 0; r < det.gridRows(); ++r)
    for (int c = 0; c < det.gridCols(); ++c) {
      const cv::Rect cell(c * cfg.cell_px, r * cfg.cell_px, cfg.cell_px, cfg.cell_px);
      if ((cell & cv::Rect(0, 0, size.width, size.height)) != cell) continue;
      ++cells;
      covered += count[r * det.gridCols() + c] > 0;
    }
  if (per_cell) *per_cell = count;
  return double(covered) / cells;
}

TEST(GridDetector, CoversTheGridOnARealImage) {
  const auto frames = test::inflightFrames();
  DetectorConfig cfg;
  GridDetector det(cfg);
  const auto pts = det.detect(frames[0].left, {});
  std::vector<int> count;
  const double cov = coverage(det, cfg, frames[0].left.size(), pts, &count);
  std::printf("real image: %zu features, %.1f%% of full cells covered\n", pts.size(), 100 * cov);
  EXPECT_GT(cov, 0.80);  // the uncovered cells are flat walls (see docs/frontend.md)
  for (int c : count) EXPECT_LE(c, cfg.max_per_cell);
  for (const auto& p : pts) {
    EXPECT_GE(p.x, cfg.border_px);
    EXPECT_GE(p.y, cfg.border_px);
    EXPECT_LE(p.x, 752 - 1 - cfg.border_px);
    EXPECT_LE(p.y, 480 - 1 - cfg.border_px);
  }
}

TEST(GridDetector, RespectsMaskAndCellBudgetOfExistingFeatures) {
  const auto frames = test::inflightFrames();
  DetectorConfig cfg;
  GridDetector det(cfg);
  const auto first = det.detect(frames[0].left, {});
  // Keep every second feature as "tracked": the detector must top cells up, not overfill.
  std::vector<cv::Point2f> existing;
  for (size_t i = 0; i < first.size(); i += 2) existing.push_back(first[i]);
  const auto fresh = det.detect(frames[0].left, existing);
  EXPECT_GT(fresh.size(), 0u);
  for (const auto& n : fresh) {
    for (const auto& e : existing) EXPECT_GT(cv::norm(n - e), cfg.mask_radius_px - 1.0);
  }
  for (size_t i = 0; i < fresh.size(); ++i)
    for (size_t j = i + 1; j < fresh.size(); ++j)
      EXPECT_GT(cv::norm(fresh[i] - fresh[j]), cfg.mask_radius_px - 1.0);
  std::vector<cv::Point2f> all = existing;
  all.insert(all.end(), fresh.begin(), fresh.end());
  std::vector<int> count;
  coverage(det, cfg, frames[0].left.size(), all, &count);
  for (int c : count) EXPECT_LE(c, cfg.max_per_cell);
}

TEST(GridDetector, LowersThresholdWhereACellYieldsNothing) {
  // Left half: strong random texture; right half: the same texture at 1/8 contrast, where
  // FAST at the nominal threshold finds nothing.
  cv::Mat noise(240, 320, CV_8UC1);
  cv::randu(noise, 0, 255);
  cv::Mat tex;
  cv::GaussianBlur(noise, tex, cv::Size(0, 0), 1.5);
  cv::normalize(tex, tex, 0, 255, cv::NORM_MINMAX);
  cv::Mat img(240, 320, CV_8UC1);
  tex(cv::Rect(0, 0, 160, 240)).copyTo(img(cv::Rect(0, 0, 160, 240)));
  cv::Mat weak;
  tex(cv::Rect(160, 0, 160, 240)).convertTo(weak, CV_8UC1, 1.0 / 8.0, 110);
  weak.copyTo(img(cv::Rect(160, 0, 160, 240)));

  DetectorConfig fixed;
  fixed.cell_px = 40;
  fixed.fast_threshold_min = fixed.fast_threshold;  // adaptation off
  GridDetector det_fixed(fixed);
  int right_fixed = 0;
  for (const auto& p : det_fixed.detect(img, {})) right_fixed += p.x >= 168;

  DetectorConfig adaptive = fixed;
  adaptive.fast_threshold_min = 4;
  GridDetector det(adaptive);
  const auto pts = det.detect(img, {});
  int right = 0;
  for (const auto& p : pts) right += p.x >= 168;
  EXPECT_EQ(right_fixed, 0);
  EXPECT_GE(right, 20);  // 4 columns x 6 rows of cells, 2 per cell: most filled
  EXPECT_LT(det.cellThreshold(6, 3), adaptive.fast_threshold);
  EXPECT_EQ(det.cellThreshold(1, 3), adaptive.fast_threshold);
}

TEST(GridDetector, DarkAndBlurredImagesStillCoverTheGrid) {
  const auto frames = test::inflightFrames();
  DetectorConfig cfg;
  DetectorConfig fixed = cfg;
  fixed.fast_threshold_min = fixed.fast_threshold;  // adaptation off
  cv::Mat dark, blur;
  frames[0].left.convertTo(dark, CV_8UC1, 0.25);
  cv::GaussianBlur(frames[0].left, blur, cv::Size(0, 0), 2.0);
  for (const cv::Mat* img : {&dark, &blur}) {
    GridDetector det(cfg), det_fixed(fixed);
    const auto pts = det.detect(*img, {});
    const double cov = coverage(det, cfg, img->size(), pts);
    const double cov_fixed = coverage(det_fixed, fixed, img->size(), det_fixed.detect(*img, {}));
    std::printf("%s: %zu features, coverage %.1f%% (%.1f%% without adaptation)\n",
                img == &dark ? "dark" : "blur", pts.size(), 100 * cov, 100 * cov_fixed);
    EXPECT_GT(cov, 0.45);
    EXPECT_GT(pts.size(), 200u);
    EXPECT_GT(cov, cov_fixed + 0.1);  // the per-cell threshold adaptation is what keeps them
  }
}

TEST(GridDetector, BlankImageAndBadInput) {
  GridDetector det(DetectorConfig{});
  EXPECT_TRUE(det.detect(cv::Mat(480, 752, CV_8UC1, cv::Scalar(100)), {}).empty());
  EXPECT_THROW(det.detect(cv::Mat(), {}), std::invalid_argument);
  EXPECT_THROW(det.detect(cv::Mat(10, 10, CV_8UC3), {}), std::invalid_argument);
}

TEST(GridDetector, GlobalCap) {
  const auto frames = test::inflightFrames();
  DetectorConfig cfg;
  cfg.max_features = 100;
  GridDetector det(cfg);
  std::vector<cv::Point2f> existing = {{100, 100}, {200, 200}};
  EXPECT_EQ(det.detect(frames[0].left, existing).size(), 98u);
}

}  // namespace
}  // namespace gvio

namespace gvio {
namespace {

TEST(KeepByGrid, LongestTracksWinCellsAndMaskRadius) {
  DetectorConfig cfg;
  cfg.cell_px = 35;
  cfg.max_per_cell = 2;
  cfg.mask_radius_px = 10;
  const cv::Size size(100, 100);
  // Cell (0,0): four points, two of them too close to each other.
  const std::vector<cv::Point2f> pts = {{5, 5}, {8, 6}, {30, 30}, {20, 5}, {50, 50}, {-1, 3}};
  const std::vector<int> prio = {1, 9, 5, 3, 1, 10};
  const auto keep = keepByGrid(pts, prio, size, cfg, 2);
  // Order: (-1,3) outside -> dropped; (8,6) p9 kept; (30,30) p5 kept (cell full now);
  // (20,5) p3 dropped (cell full); (5,5) p1 dropped (within 10 px of (8,6)); (50,50) kept.
  EXPECT_EQ(keep, (std::vector<uint8_t>{0, 1, 1, 0, 1, 0}));
  EXPECT_THROW(keepByGrid(pts, {1}, size, cfg, 2), std::invalid_argument);
  // A larger cap keeps (20,5) too.
  EXPECT_EQ(keepByGrid(pts, prio, size, cfg, 3), (std::vector<uint8_t>{0, 1, 1, 1, 1, 0}));
}

}  // namespace
}  // namespace gvio
