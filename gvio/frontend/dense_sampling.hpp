#pragma once
// Dense-to-sparse extraction (paper eq. 4 and 6): bilinear sampling of a dense flow or
// uncertainty map at sub-pixel feature locations, min-max normalization of a dense
// uncertainty map, and the left-right consistency error that the classical dense matcher uses
// as its uncertainty proxy. Free functions shared by every dense matcher (DIS, SEA-RAFT).
#include <opencv2/core.hpp>
#include <vector>

#include "gvio/core/lie.hpp"

namespace gvio {

// Bilinear interpolation over the four nearest pixels (eq. 4) of a CV_32FC1 or CV_32FC2 map
// at uv (x = column, y = row). Writes map.channels() values to out. False (out untouched)
// when uv is outside [0, w-1] x [0, h-1] or not finite.
bool sampleBilinear(const cv::Mat& map, const Vec2& uv, double* out);

// Eq. 6: (s - min s) / (max s - min s + eps), over the whole map; CV_32FC1 in and out.
cv::Mat normalizeMinMax(const cv::Mat& sigma, double eps);

// Left-right consistency error |f(x) + b(x + f(x))| (px) of a forward flow f (CV_32FC2, A->B)
// and a backward flow b (B->A). Pixels whose target leaves the image get `cap`; all values
// are clamped to at most `cap`. CV_32FC1.
cv::Mat forwardBackwardError(const cv::Mat& flow_fw, const cv::Mat& flow_bw, double cap);

// Eq. 4 at every point: uv_b = uv_a + flow(uv_a). sigma_hat (optional, CV_32FC1, already
// normalized) is sampled the same way into uncertainty (else uncertainty gets -1). valid is
// false where a point or its target is outside the image.
void sampleDenseMatches(const cv::Mat& flow, const cv::Mat& sigma_hat,
                        const std::vector<Vec2>& uv_a, std::vector<Vec2>* uv_b,
                        std::vector<double>* uncertainty, std::vector<uint8_t>* valid);

}  // namespace gvio
