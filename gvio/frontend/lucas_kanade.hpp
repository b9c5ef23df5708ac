#pragma once
// gvio's pyramidal Lucas-Kanade kernel (translation model), the inner loop of trackKlt.
//
// The same algorithm and stopping rules as OpenCV's calcOpticalFlowPyrLK (it reads the same
// pyramid: cv::buildOpticalFlowPyramid with Scharr derivatives and padded borders), computed
// in float instead of 14-bit fixed point, with each window row processed as 8- or 16-float
// vectors (AVX2/FMA or AVX-512 where the CPU has them; a portable version elsewhere). Per
// point and level: the template and its gradients are interpolated once and give the 2x2
// normal matrix; each iteration samples the target window bilinearly, forms
// b = sum (J - I) grad I and steps by -A^-1 b.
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
  // Tests force a kernel to compare them. The SIMD kernels read whole vector rows, so they
  // need lanes * ceil(win_px / lanes) of pyramid padding (lkPaddingFor); with less the
  // portable kernel runs.
  LkKernel kernel = LkKernel::kAuto;
};

// Pyramid padding (the winSize to give cv::buildOpticalFlowPyramid) that lets every kernel
// track windows up to win_px.
inline int lkPaddingFor(int win_px) { return (win_px + 15) / 16 * 16; }

LkKernel lkKernelFor(int win_px);   // what kAuto picks on this CPU
bool lkKernelAvailable(LkKernel k);  // whether this CPU can run k

// Tracks prev_pts from pyramid `from` to `to` (both as cv::buildOpticalFlowPyramid makes
// them with derivatives, padded by at least win_px). next_pts: output (and input with
// use_initial). status[i] = 0 where the point left the image, its window was textureless
// (min_eig) at the base level, or the padding does not allow the window.
void lucasKanadePyr(const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to,
                    const std::vector<cv::Point2f>& prev_pts, std::vector<cv::Point2f>* next_pts,
                    std::vector<uint8_t>* status, const LkParams& p);

// Whether a pyramid of this format (image + derivative per level) has padding for win_px.
bool lkPyramidFits(const std::vector<cv::Mat>& pyr, int win_px);

}  // namespace gvio
