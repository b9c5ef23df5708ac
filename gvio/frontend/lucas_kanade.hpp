#pragma once
// gvio's pyramidal Lucas-Kanade kernel (translation model), the inner loop of trackKlt.
//
// The same algorithm and stopping rules as OpenCV's calcOpticalFlowPyrLK (on the same padded
// pyramids of cv::buildOpticalFlowPyramid, with or without its derivative images), computed
// in float instead of 14-bit fixed point, with each window row processed as 8- or 16-float
// vectors (AVX2/FMA or AVX-512 where the CPU has them; a portable version elsewhere). Per
// point and level: the template is interpolated once with a 1 px ring, its Scharr gradients
// (OpenCV's) are taken from it and give the 2x2 normal matrix; each iteration samples the
// target window bilinearly, forms b = sum (J - I) grad I and steps by -A^-1 b (with gain
// compensation: b = sum (alpha J - I) grad I, alpha = sum I / sum J over the window).
// 1.7-2.2x faster than OpenCV 4.6's SSE2 kernel at 8-9 px windows, ~4x at 21 px, one thread
// (docs/frontend.md, "Speed").
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace gvio {

// Which implementation runs the per-point loop. kAuto: the fastest this CPU has for the
// window (AVX-512 where it needs fewer steps per row than AVX2, else AVX2, else portable).
enum class LkKernel { kAuto, kPortable, kAvx2, kAvx512 };

struct LkParams {
  int win_px = 9;          // window side (odd or even; centred like OpenCV's)
  int max_level = 3;       // coarsest level (0 = base image only)
  int max_iters = 10;      // iterations per level
  double eps = 0.03;       // stop when the step is shorter than this (px)
  double min_eig = 1e-4;   // OpenCV's minimum eigenvalue (of the window's gradient matrix / N)
  bool use_initial = false;  // start from *next instead of the previous positions
  // Gain compensation: each iteration minimises sum (alpha J - I)^2 with alpha = sum I / sum J
  // over the window, so a brightness scale between the two images (auto-exposure, flicker,
  // left/right gain) does not bias or break the track.
  bool gain_compensation = false;
  // Tests force a kernel to compare them.
  LkKernel kernel = LkKernel::kAuto;
};

// Pyramid padding (the winSize to give cv::buildOpticalFlowPyramid) that lets every kernel
// track windows up to win_px: the window's patch with its 1 px ring, W + 2 columns, is read
// in whole vector rows of up to 16 lanes.
inline int lkPaddingFor(int win_px) { return (win_px + 2 + 15) / 16 * 16; }

LkKernel lkKernelFor(int win_px);   // what kAuto picks on this CPU
bool lkKernelAvailable(LkKernel k);  // whether this CPU can run k

// Tracks prev_pts from pyramid `from` to `to` (both as cv::buildOpticalFlowPyramid makes
// them, with or without derivatives, padded by at least lkPaddingFor(win_px); throws
// otherwise). next_pts: output (and input with use_initial). status[i] = 0 where the point
// left the image or its window was textureless (min_eig) at the base level.
void lucasKanadePyr(const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to,
                    const std::vector<cv::Point2f>& prev_pts, std::vector<cv::Point2f>* next_pts,
                    std::vector<uint8_t>* status, const LkParams& p);

// Whether a pyramid of this format (8-bit images, optionally each followed by its derivative)
// has the padding lkPaddingFor(win_px) on every level.
bool lkPyramidFits(const std::vector<cv::Mat>& pyr, int win_px);

// Levels of such a pyramid (its images, whether or not derivatives follow them).
int lkPyramidLevels(const std::vector<cv::Mat>& pyr);

}  // namespace gvio
