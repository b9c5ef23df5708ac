#include "gvio/frontend/lucas_kanade.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <stdexcept>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace gvio {
namespace {

// Window buffers of one point: the interpolated patch P (window + a 1 px ring, for the
// gradients), the template I and its gradients: rows of `stride` floats.
struct Window {
  std::vector<float> P, I, gx, gy;
  int W = 0, stride = 0;
  void resize(int w) {
    if (w == W) return;
    W = w;
    // Widest row read: the patch's W + 2 columns in 16-lane chunks, plus 2 lanes of overhang
    // of the gradient reads at columns x - 1 ... x + lanes.
    stride = (w + 2 + 15) / 16 * 16 + 16;
    for (auto* v : {&P, &I, &gx, &gy}) v->assign(static_cast<size_t>((W + 2) * stride), 0.0f);
  }
};

// Lane masks: loadu(kLaneMask + 16 - v) holds 1 in lanes 0 ... v - 1 and 0 above (v <= 16).
alignas(64) constexpr float kLaneMask[32] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,
                                            0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};

struct Level {
  const uint8_t* img = nullptr;  // pixel (0, 0)
  size_t img_step = 0;           // in bytes
  int cols = 0, rows = 0;
};

// Images per level: 1 (images only) or 2 (image, Scharr derivative: OpenCV's format with
// derivatives, whose derivatives this kernel does not read).
int levelStride(const std::vector<cv::Mat>& pyr) {
  return pyr.size() >= 2 && pyr[1].type() == CV_16SC2 ? 2 : 1;
}

Level levelOf(const std::vector<cv::Mat>& pyr, int l) {
  Level L;
  const cv::Mat& im = pyr[static_cast<size_t>(levelStride(pyr) * l)];
  L.img = im.ptr<uint8_t>(0);
  L.img_step = im.step[0];
  L.cols = im.cols, L.rows = im.rows;
  return L;
}

// OpenCV's texture test: the smallest eigenvalue of the window's gradient matrix per pixel,
// in its units (14-bit fixed point of 32x Scharr derivatives: its matrix is ours x 2^-10),
// and a non-singular determinant.
inline bool hessianUsable(float A11, float A12, float A22, int n, double min_eig) {
  constexpr float kCv = 1024.0f / (1 << 20);
  const float D = A11 * A22 - A12 * A12;
  const float me =
      (A22 + A11 - std::sqrt((A11 - A22) * (A11 - A22) + 4.f * A12 * A12)) * kCv / (2.0f * n);
  return !(me < min_eig || D * kCv * kCv < FLT_EPSILON);
}

// The kernel (lucas_kanade_kernel.inc) with one-float "vectors": the portable version.
namespace portable {
struct V {
  static constexpr int kLanes = 1;
  using F = float;
  static F set1(float v) { return v; }
  static F zero() { return 0.0f; }
  static F loadu(const float* p) { return *p; }
  static void storeu(float* p, F v) { *p = v; }
  static F add(F a, F b) { return a + b; }
  static F sub(F a, F b) { return a - b; }
  static F mul(F a, F b) { return a * b; }
  static F fmadd(F a, F b, F c) { return a * b + c; }
  static float hsum(F v) { return v; }
  static F loadPixels(const uint8_t* p) { return static_cast<float>(*p); }
};
using T = V;
#include "gvio/frontend/lucas_kanade_kernel.inc"
}  // namespace portable

#if defined(__x86_64__)
// The same kernel for two instruction sets: AVX2 processes a window row in chunks of 8
// pixels, AVX-512 in chunks of 16 (and one of 8 where at most 8 remain), so a 9 px row is one
// AVX-512 step instead of two AVX2 ones and a 21 px row 16 + 8 lanes instead of 8 + 8 + 8.
// Per-function target ISA: GCC's target pragma; clang ignores it and takes an attribute
// region instead (the fuzz build, `make fuzz`, compiles with clang).
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,fma"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#endif
namespace avx2 {
struct V {
  static constexpr int kLanes = 8;
  using F = __m256;
  static F set1(float v) { return _mm256_set1_ps(v); }
  static F zero() { return _mm256_setzero_ps(); }
  static F loadu(const float* p) { return _mm256_loadu_ps(p); }
  static void storeu(float* p, F v) { _mm256_storeu_ps(p, v); }
  static F add(F a, F b) { return _mm256_add_ps(a, b); }
  static F sub(F a, F b) { return _mm256_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm256_mul_ps(a, b); }
  static F fmadd(F a, F b, F c) { return _mm256_fmadd_ps(a, b, c); }
  static float hsum(F v) {
    const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
    return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
  }
  static F loadPixels(const uint8_t* p) {
    return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
  }
};
using T = V;
#include "gvio/frontend/lucas_kanade_kernel.inc"
}  // namespace avx2
#if defined(__clang__)
#pragma clang attribute pop
#pragma clang attribute push(__attribute__((target("avx512f,avx512bw,fma"))), apply_to = function)
#else
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,fma")
#endif
#pragma GCC diagnostic push
// GCC 12 false positive inside its own avx512fintrin.h (the undefined pass-through operand
// of _mm512_reduce_add_ps's extracts), reported as "maybe" or as certain depending on inlining.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
namespace avx512 {
struct V {
  static constexpr int kLanes = 16;
  using F = __m512;
  static F set1(float v) { return _mm512_set1_ps(v); }
  static F zero() { return _mm512_setzero_ps(); }
  static F loadu(const float* p) { return _mm512_loadu_ps(p); }
  static void storeu(float* p, F v) { _mm512_storeu_ps(p, v); }
  static F add(F a, F b) { return _mm512_add_ps(a, b); }
  static F sub(F a, F b) { return _mm512_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm512_mul_ps(a, b); }
  static F fmadd(F a, F b, F c) { return _mm512_fmadd_ps(a, b, c); }
  static float hsum(F v) { return _mm512_reduce_add_ps(v); }
  static F loadPixels(const uint8_t* p) {
    return _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))));
  }
};
using T = avx2::V;  // an 8-lane tail chunk where at most 8 columns remain
#include "gvio/frontend/lucas_kanade_kernel.inc"
}  // namespace avx512
#pragma GCC diagnostic pop
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif  // __x86_64__

bool cpuHas(LkKernel k) {
#if defined(__x86_64__)
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  static const bool avx512 = avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw");
  if (k == LkKernel::kAvx2) return avx2;
  if (k == LkKernel::kAvx512) return avx512;
#endif
  return k == LkKernel::kPortable;
}

int roundUp(int w, int lanes) { return (w + lanes - 1) / lanes * lanes; }
int padding(const cv::Mat& m) {
  cv::Size whole;
  cv::Point ofs;
  m.locateROI(whole, ofs);
  return std::min({ofs.x, ofs.y, whole.width - m.cols - ofs.x, whole.height - m.rows - ofs.y});
}

}  // namespace

LkKernel lkKernelFor(int win_px) {
  // The wider vectors only where they need fewer steps per window row (e.g. 9 px: one
  // 16-lane step instead of two 8-lane ones; 8 px: one 8-lane step either way).
  if (cpuHas(LkKernel::kAvx512) &&
      (!cpuHas(LkKernel::kAvx2) || roundUp(win_px, 16) / 16 < roundUp(win_px, 8) / 8))
    return LkKernel::kAvx512;
  if (cpuHas(LkKernel::kAvx2)) return LkKernel::kAvx2;
  return LkKernel::kPortable;
}

bool lkKernelAvailable(LkKernel k) { return k == LkKernel::kAuto || cpuHas(k); }

int lkPyramidLevels(const std::vector<cv::Mat>& pyr) {
  return static_cast<int>(pyr.size()) / levelStride(pyr);
}

bool lkPyramidFits(const std::vector<cv::Mat>& pyr, int win_px) {
  const int step = levelStride(pyr);
  if (pyr.empty() || pyr.size() % step != 0) return false;
  for (size_t i = 0; i < pyr.size(); i += step) {
    const cv::Mat& m = pyr[i];
    if (m.empty() || m.type() != CV_8UC1 || padding(m) < lkPaddingFor(win_px)) return false;
  }
  return true;
}

void lucasKanadePyr(const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to,
                    const std::vector<cv::Point2f>& prev_pts, std::vector<cv::Point2f>* next_pts,
                    std::vector<uint8_t>* status, const LkParams& p) {
  const size_t n = prev_pts.size();
  if (p.win_px < 2) throw std::invalid_argument("lucasKanadePyr: window side must be >= 2");
  if (!lkPyramidFits(from, p.win_px) || !lkPyramidFits(to, p.win_px))
    throw std::invalid_argument(
        "lucasKanadePyr: pyramids need 8-bit levels padded by lkPaddingFor(win_px)");
  if (p.use_initial && next_pts->size() != n)
    throw std::invalid_argument("lucasKanadePyr: initial positions missing");
  const LkKernel k = p.kernel == LkKernel::kAuto ? lkKernelFor(p.win_px) : p.kernel;
  if (!cpuHas(k)) throw std::invalid_argument("lucasKanadePyr: this CPU lacks the kernel asked for");
  if (!p.use_initial) next_pts->assign(n, cv::Point2f());
  status->assign(n, 0);
  const int max_level =
      std::max(0, std::min({p.max_level, lkPyramidLevels(from) - 1, lkPyramidLevels(to) - 1}));
  std::vector<Level> A(static_cast<size_t>(max_level) + 1), B(A.size());
  for (int l = 0; l <= max_level; ++l) {
    A[static_cast<size_t>(l)] = levelOf(from, l);
    B[static_cast<size_t>(l)] = levelOf(to, l);
  }
  thread_local Window w;
  w.resize(p.win_px);
  auto run = [&](auto track) {
    for (size_t i = 0; i < n; ++i)
      (*status)[i] = track(A.data(), B.data(), max_level, prev_pts[i], &(*next_pts)[i], p, &w);
  };
#if defined(__x86_64__)
  if (k == LkKernel::kAvx512) return run(avx512::trackPoint);
  if (k == LkKernel::kAvx2) return run(avx2::trackPoint);
#endif
  run(portable::trackPoint);
}

}  // namespace gvio
