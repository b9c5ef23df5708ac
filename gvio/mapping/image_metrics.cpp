#include "gvio/mapping/image_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace gvio {

cv::Mat toUnitFloat(const cv::Mat& image) {
  cv::Mat f;
  if (image.type() == CV_8UC1)
    image.convertTo(f, CV_32F, 1.0 / 255.0);
  else if (image.type() == CV_32FC1)
    f = image;
  else
    throw std::invalid_argument("image metrics: expected CV_8UC1 or CV_32FC1");
  return f;
}

double psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  const cv::Mat fa = toUnitFloat(a), fb = toUnitFloat(b);
  if (fa.size() != fb.size()) throw std::invalid_argument("psnr: images differ in size");
  cv::Mat d = fa - fb;
  d = d.mul(d);
  const double mse = mask.empty() ? cv::mean(d)[0] : cv::mean(d, mask)[0];
  if (mse <= 1e-10) return 99.0;
  return 10.0 * std::log10(1.0 / mse);
}

double ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat x, y;
  toUnitFloat(a).convertTo(x, CV_64F);
  toUnitFloat(b).convertTo(y, CV_64F);
  if (x.size() != y.size()) throw std::invalid_argument("ssim: images differ in size");
  const double C1 = 1e-4, C2 = 9e-4;
  const cv::Size win(11, 11);
  auto blur = [&](const cv::Mat& m) {
    cv::Mat r;
    cv::GaussianBlur(m, r, win, 1.5, 1.5, cv::BORDER_REFLECT);
    return r;
  };
  const cv::Mat mx = blur(x), my = blur(y);
  const cv::Mat sxx = blur(x.mul(x)) - mx.mul(mx);
  const cv::Mat syy = blur(y.mul(y)) - my.mul(my);
  const cv::Mat sxy = blur(x.mul(y)) - mx.mul(my);
  cv::Mat num = (2 * mx.mul(my) + C1).mul(2 * sxy + C2);
  cv::Mat den = (mx.mul(mx) + my.mul(my) + C1).mul(sxx + syy + C2);
  cv::Mat map;
  cv::divide(num, den, map);
  return mask.empty() ? cv::mean(map)[0] : cv::mean(map, mask)[0];
}

}  // namespace gvio
