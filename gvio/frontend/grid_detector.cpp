#include "gvio/frontend/grid_detector.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <stdexcept>

namespace gvio {
namespace {

constexpr int kFastRadius = 3;  // FAST's Bresenham circle: needs 3 px around a pixel

}  // namespace

void GridDetector::resize(const cv::Size& size) {
  if (size == size_) return;
  if (cfg_.cell_px < 4) throw std::invalid_argument("detector.cell_px must be >= 4");
  size_ = size;
  cols_ = (size.width + cfg_.cell_px - 1) / cfg_.cell_px;
  rows_ = (size.height + cfg_.cell_px - 1) / cfg_.cell_px;
  thresholds_.assign(static_cast<size_t>(cols_) * rows_, cfg_.fast_threshold);
}

std::vector<cv::KeyPoint> GridDetector::detectCell(const cv::Mat& img, const cv::Mat& mask,
                                                   int col, int row) {
  const int b = std::max(cfg_.border_px, kFastRadius);
  const cv::Rect inner = cv::Rect(col * cfg_.cell_px, row * cfg_.cell_px, cfg_.cell_px,
                                  cfg_.cell_px) &
                         cv::Rect(b, b, img.cols - 2 * b, img.rows - 2 * b);
  std::vector<cv::KeyPoint> kept;
  if (inner.area() <= 0) return kept;
  // FAST cannot score pixels within 3 px of the ROI edge: widen the ROI, filter afterwards.
  const cv::Rect roi = (inner + cv::Size(2 * kFastRadius, 2 * kFastRadius)) -
                       cv::Point(kFastRadius, kFastRadius);
  const cv::Rect roi_clipped = roi & cv::Rect(0, 0, img.cols, img.rows);
  const cv::Mat patch = img(roi_clipped);
  int& thr = thresholds_[row * cols_ + col];
  std::vector<cv::KeyPoint> kps;
  for (;;) {
    kps.clear();
    cv::FAST(patch, kps, thr, /*nonmaxSuppression=*/true);
    for (const cv::KeyPoint& kp : kps) {
      const cv::Point2f p = kp.pt + cv::Point2f(roi_clipped.x, roi_clipped.y);
      const cv::Point ip(cvRound(p.x), cvRound(p.y));
      if (!inner.contains(ip) || mask.at<uint8_t>(ip) == 0) continue;
      cv::KeyPoint k = kp;
      k.pt = p;
      kept.push_back(k);
    }
    if (!kept.empty() || thr - cfg_.fast_threshold_step < cfg_.fast_threshold_min) break;
    thr -= cfg_.fast_threshold_step;  // nothing here: lower this cell's threshold and retry
  }
  // Plenty of corners at a lowered threshold: the texture came back, creep back up.
  if (kept.size() >= 8 && thr < cfg_.fast_threshold)
    thr = std::min(cfg_.fast_threshold, thr + cfg_.fast_threshold_step);
  std::sort(kept.begin(), kept.end(),
            [](const cv::KeyPoint& a, const cv::KeyPoint& c) { return a.response > c.response; });
  return kept;
}

std::vector<cv::Point2f> GridDetector::detect(const cv::Mat& img,
                                              const std::vector<cv::Point2f>& existing) {
  if (img.empty() || img.type() != CV_8UC1)
    throw std::invalid_argument("GridDetector::detect: expected a non-empty CV_8UC1 image");
  resize(img.size());
  std::vector<int> count(thresholds_.size(), 0);
  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(255));
  const int r = cfg_.mask_radius_px;
  for (const cv::Point2f& p : existing) {
    const int c = static_cast<int>(p.x) / cfg_.cell_px, w = static_cast<int>(p.y) / cfg_.cell_px;
    if (p.x < 0 || p.y < 0 || c >= cols_ || w >= rows_) continue;
    ++count[w * cols_ + c];
    if (r > 0) cv::circle(mask, cv::Point(cvRound(p.x), cvRound(p.y)), r, cv::Scalar(0), -1);
  }
  int budget = cfg_.max_features > 0
                   ? std::max(0, cfg_.max_features - static_cast<int>(existing.size()))
                   : 1 << 30;
  if (budget == 0) return {};  // the pool is full: skip the per-cell FAST passes
  std::vector<cv::KeyPoint> candidates;
  for (int row = 0; row < rows_; ++row) {
    for (int col = 0; col < cols_; ++col) {
      int need = cfg_.max_per_cell - count[row * cols_ + col];
      if (need <= 0) continue;
      for (const cv::KeyPoint& kp : detectCell(img, mask, col, row)) {
        const cv::Point ip(cvRound(kp.pt.x), cvRound(kp.pt.y));
        if (mask.at<uint8_t>(ip) == 0) continue;  // too close to one picked just before
        candidates.push_back(kp);
        if (r > 0) cv::circle(mask, ip, r, cv::Scalar(0), -1);
        if (--need == 0) break;
      }
    }
  }
  if (static_cast<int>(candidates.size()) > budget) {
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const cv::KeyPoint& a, const cv::KeyPoint& c) {
                       return a.response > c.response;
                     });
    candidates.resize(budget);
  }
  std::vector<cv::Point2f> out;
  out.reserve(candidates.size());
  for (const cv::KeyPoint& kp : candidates) out.push_back(kp.pt);
  return out;
}

std::vector<uint8_t> keepByGrid(const std::vector<cv::Point2f>& pts,
                                const std::vector<int>& priority, const cv::Size& size,
                                const DetectorConfig& cfg, int cell_cap) {
  if (pts.size() != priority.size()) throw std::invalid_argument("keepByGrid: size mismatch");
  const int cols = (size.width + cfg.cell_px - 1) / cfg.cell_px;
  const int rows = (size.height + cfg.cell_px - 1) / cfg.cell_px;
  std::vector<size_t> order(pts.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return priority[a] > priority[b]; });
  std::vector<int> count(static_cast<size_t>(cols) * rows, 0);
  cv::Mat mask(size, CV_8UC1, cv::Scalar(255));
  std::vector<uint8_t> keep(pts.size(), 0);
  const int r = cfg.mask_radius_px;
  for (size_t i : order) {
    const cv::Point ip(cvRound(pts[i].x), cvRound(pts[i].y));
    if (ip.x < 0 || ip.y < 0 || ip.x >= size.width || ip.y >= size.height) continue;
    int& c = count[(ip.y / cfg.cell_px) * cols + ip.x / cfg.cell_px];
    if (c >= cell_cap || mask.at<uint8_t>(ip) == 0) continue;
    ++c;
    keep[i] = 1;
    if (r > 0) cv::circle(mask, ip, r, cv::Scalar(0), -1);
  }
  return keep;
}

}  // namespace gvio
