#include "gvio/frontend/dense_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gvio {

bool sampleBilinear(const cv::Mat& map, const Vec2& uv, double* out) {
  if (map.depth() != CV_32F || map.channels() > 2)
    throw std::invalid_argument("sampleBilinear: expected CV_32FC1 or CV_32FC2");
  const double x = uv.x(), y = uv.y();
  if (!std::isfinite(x) || !std::isfinite(y)) return false;
  if (x < 0.0 || y < 0.0 || x > map.cols - 1 || y > map.rows - 1) return false;
  // Four neighbours; at the last row/column the upper neighbour is the same pixel.
  const int x0 = std::min(static_cast<int>(x), map.cols - 1);
  const int y0 = std::min(static_cast<int>(y), map.rows - 1);
  const int x1 = std::min(x0 + 1, map.cols - 1);
  const int y1 = std::min(y0 + 1, map.rows - 1);
  const double ax = x - x0, ay = y - y0;
  const double w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay);
  const double w10 = (1 - ax) * ay, w11 = ax * ay;
  const int c = map.channels();
  const float* r0 = map.ptr<float>(y0);
  const float* r1 = map.ptr<float>(y1);
  for (int k = 0; k < c; ++k) {
    out[k] = w00 * r0[x0 * c + k] + w01 * r0[x1 * c + k] + w10 * r1[x0 * c + k] +
             w11 * r1[x1 * c + k];
  }
  return true;
}

cv::Mat normalizeMinMax(const cv::Mat& sigma, double eps) {
  if (sigma.type() != CV_32FC1) throw std::invalid_argument("normalizeMinMax: expected CV_32FC1");
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(sigma, &lo, &hi);
  cv::Mat out;
  sigma.convertTo(out, CV_32F, 1.0 / (hi - lo + eps), -lo / (hi - lo + eps));
  return out;
}

cv::Mat forwardBackwardError(const cv::Mat& flow_fw, const cv::Mat& flow_bw, double cap) {
  if (flow_fw.type() != CV_32FC2 || flow_bw.type() != CV_32FC2 ||
      flow_fw.size() != flow_bw.size())
    throw std::invalid_argument("forwardBackwardError: expected two CV_32FC2 of one size");
  // sampleBilinear's rules (bounds, neighbours clamped at the last row/column), inlined and in
  // float: this runs at every pixel of every dense stereo pair (12% of a default front-end
  // frame with the per-pixel call in double).
  const int cols = flow_fw.cols, rows = flow_fw.rows;
  const float xmax = static_cast<float>(cols - 1), ymax = static_cast<float>(rows - 1);
  const float fcap = static_cast<float>(cap);
  const float fcap2 = fcap * fcap;
  const uchar* bw = flow_bw.data;
  const size_t bw_step = flow_bw.step[0];
  cv::Mat err(flow_fw.size(), CV_32FC1);
  for (int y = 0; y < rows; ++y) {
    const cv::Vec2f* f = flow_fw.ptr<cv::Vec2f>(y);
    float* e = err.ptr<float>(y);
    // Squared errors first; the cap and the square root after, with OpenCV's SIMD loops.
    for (int x = 0; x < cols; ++x) {
      const float tx = static_cast<float>(x) + f[x][0], ty = static_cast<float>(y) + f[x][1];
      // Also false for NaN.
      if (!(tx >= 0.0f && ty >= 0.0f && tx <= xmax && ty <= ymax)) {
        e[x] = fcap2;
        continue;
      }
      const int x0 = std::min(static_cast<int>(tx), cols - 1);
      const int y0 = std::min(static_cast<int>(ty), rows - 1);
      const int x1 = std::min(x0 + 1, cols - 1), y1 = std::min(y0 + 1, rows - 1);
      const float ax = tx - static_cast<float>(x0), ay = ty - static_cast<float>(y0);
      const auto* r0 = reinterpret_cast<const cv::Vec2f*>(bw + static_cast<size_t>(y0) * bw_step);
      const auto* r1 = reinterpret_cast<const cv::Vec2f*>(bw + static_cast<size_t>(y1) * bw_step);
      const cv::Vec2f top = r0[x0] + ax * (r0[x1] - r0[x0]);
      const cv::Vec2f bottom = r1[x0] + ax * (r1[x1] - r1[x0]);
      const cv::Vec2f b = top + ay * (bottom - top);
      const float ex = f[x][0] + b[0], ey = f[x][1] + b[1];
      e[x] = ex * ex + ey * ey;
    }
  }
  cv::min(err, fcap2, err);
  cv::sqrt(err, err);
  return err;
}

void sampleDenseMatches(const cv::Mat& flow, const cv::Mat& sigma_hat,
                        const std::vector<Vec2>& uv_a, std::vector<Vec2>* uv_b,
                        std::vector<double>* uncertainty, std::vector<uint8_t>* valid) {
  const size_t n = uv_a.size();
  uv_b->assign(n, Vec2::Zero());
  uncertainty->assign(n, -1.0);
  valid->assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    double f[2];
    if (!sampleBilinear(flow, uv_a[i], f)) continue;
    (*uv_b)[i] = uv_a[i] + Vec2(f[0], f[1]);
    const Vec2& t = (*uv_b)[i];
    if (t.x() < 0 || t.y() < 0 || t.x() > flow.cols - 1 || t.y() > flow.rows - 1) continue;
    if (!sigma_hat.empty()) {
      double s = 0.0;
      sampleBilinear(sigma_hat, uv_a[i], &s);
      (*uncertainty)[i] = std::clamp(s, 0.0, 1.0);
    }
    (*valid)[i] = 1;
  }
}

}  // namespace gvio
