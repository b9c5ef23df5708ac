#pragma once
// FAST corners on a grid of cells (paper eq. 2). Each cell keeps at most `max_per_cell`
// features (existing tracks count); new corners keep `mask_radius_px` from existing ones and
// from each other. Each cell has its own FAST threshold: lowered step-wise where the cell
// yields no corner (weak texture, dark or blurred images), raised back toward the nominal
// value where it yields plenty, so that features cover the grid in any image.
#include <opencv2/core.hpp>
#include <vector>

#include "gvio/frontend/frontend_config.hpp"

namespace gvio {

class GridDetector {
 public:
  explicit GridDetector(const DetectorConfig& cfg) : cfg_(cfg) {}

  // New corners in `img` (CV_8UC1), strongest first within each cell. `existing` are the
  // positions of features already tracked in this image.
  std::vector<cv::Point2f> detect(const cv::Mat& img, const std::vector<cv::Point2f>& existing);

  int gridCols() const { return cols_; }
  int gridRows() const { return rows_; }
  // The adapted threshold of a cell (after the last detect()).
  int cellThreshold(int col, int row) const { return thresholds_[row * cols_ + col]; }

 private:
  void resize(const cv::Size& size);
  // Corners of one cell at the cell's adaptive threshold, filtered by border and mask.
  std::vector<cv::KeyPoint> detectCell(const cv::Mat& img, const cv::Mat& mask, int col,
                                       int row);

  DetectorConfig cfg_;
  cv::Size size_;
  int cols_ = 0, rows_ = 0;
  std::vector<int> thresholds_;
};

// Density control of tracked features (tracks drift into each other's cells): visits points in
// order of decreasing priority (e.g. track length) and keeps one when its cell holds fewer
// than `cell_cap` kept points and no kept point lies within cfg.mask_radius_px. Returns a
// keep-flag per point. Points outside the image are dropped.
std::vector<uint8_t> keepByGrid(const std::vector<cv::Point2f>& pts,
                                const std::vector<int>& priority, const cv::Size& size,
                                const DetectorConfig& cfg, int cell_cap);

}  // namespace gvio
