#pragma once
// Pyramidal Lucas-Kanade tracking (paper eq. 1: Z_cur ~ N(z_pre + f_klt, Sigma_obs)) with a
// forward-backward check, plus the gyro rotation prior used as the initial guess.
#include <opencv2/core.hpp>
#include <vector>

#include "gvio/core/camera.hpp"
#include "gvio/core/lie.hpp"
#include "gvio/frontend/frontend_config.hpp"

namespace gvio {

// An image pyramid as cv::buildOpticalFlowPyramid makes it (with Scharr derivative images
// only for frontend.klt.impl = opencv, whose kernel reads them); reused across
// the temporal tracker (as "current" then "previous") and the KLT stereo matcher.
// `levels` < 0: cfg.pyr_levels; `win_px` <= 0: cfg.win_px (the border is padded for the
// largest window that will track in the pyramid).
using Pyramid = std::vector<cv::Mat>;
Pyramid buildPyramid(const cv::Mat& img, const KltConfig& cfg, int levels = -1,
                     int win_px = 0);

struct KltResult {
  std::vector<cv::Point2f> pts;  // tracked positions in the target image
  std::vector<uint8_t> ok;       // forward and backward converged, FB error small, in image
  std::vector<float> fb_err;     // forward-backward error (px); inf where not tracked
};

// Tracks `pts` from `from` to `to`; `init` (optional, same size as pts) are initial guesses
// in `to` (e.g. predictRotated). A point is ok when both directions converge, the
// round trip returns within cfg.fb_max_px and the result lies `border` px inside the image.
// `levels` < 0 uses cfg.pyr_levels; the pyramids must have at least that many levels.
KltResult trackKlt(const Pyramid& from, const Pyramid& to, const std::vector<cv::Point2f>& pts,
                   const std::vector<cv::Point2f>* init, const KltConfig& cfg,
                   double border = 1.0, int levels = -1);

// Rotation-only prediction: uv_k = pi(R_ck_ckm1 * pi^-1(uv_km1)), the pixel a point at
// infinity moves to under the camera rotation (the gyro prior). False if (un)projection fails.
bool predictRotated(const CameraModel& cam, const Mat3& R_ck_ckm1, const Vec2& uv_km1,
                    Vec2* uv_k);

}  // namespace gvio
