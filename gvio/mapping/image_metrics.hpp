#pragma once
// Image quality against a reference: PSNR and SSIM (Wang et al., IEEE TIP 2004: 11x11
// Gaussian window, sigma 1.5, C1 = (0.01 L)^2, C2 = (0.03 L)^2, L = 1). Both images CV_32FC1
// in [0,1] (8-bit images are scaled by 1/255).
#include <opencv2/core.hpp>

namespace gvio {

cv::Mat toUnitFloat(const cv::Mat& image);  // CV_8UC1 / CV_32FC1 -> CV_32FC1 in [0,1]
// 10 log10(1 / MSE) over all pixels (or those where mask != 0); 99 dB caps identical images.
double psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = cv::Mat());
// Mean SSIM over the image (or over mask != 0).
double ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = cv::Mat());

}  // namespace gvio
