// The Lucas-Kanade kernel of lucas_kanade.cpp, the one source of every version: included
// once per instruction set (portable with one-float "vectors"; AVX2 and AVX-512 inside
// `#pragma GCC target` regions), each time in a namespace that defines the vector traits V
// and T (the traits of a narrower tail chunk; T = V where there is none):
//   kLanes, F (float vector), set1, zero, loadu, storeu, sub, mul, fmadd, hsum,
//   loadPixels (kLanes uint8 -> float), loadDeriv (kLanes (gx, gy) int16 pairs -> two vectors).
// A window row is cut into chunks of V::kLanes pixels, the last one of T::kLanes pixels where
// the remainder fits it (21 px with AVX-512: 16 + 8 lanes instead of 16 + 16). Chunk lanes
// beyond the window get zero template gradients, so they add nothing to the sums. A window
// read reaches Wp + 1 pixels right of its left edge (Wp: the chunk widths added up, at most
// 16 * ceil(W / 16)), so the pyramids need that much padding (lkPaddingFor).
//
// Bilinear interpolation is done separably: each image row is interpolated along x once and
// every output row blends two such rows along y, so a row read serves two output rows (the
// four-tap form reads every row twice). The results equal the four-tap form up to float
// rounding.

// One chunk of the template: interpolates pixels and gradients of window columns
// [x, x + U::kLanes) at (ix + x + a, iy + b), stores them in rows of stride Wp, and adds
// the chunk's gradient products to *h (A11, A12, A22). `valid`: lanes inside the window.
template <class U>
inline void templateChunk(const Level& A, int ix, int iy, int W, int Wp, int x, int valid,
                          float a, float b, float* Ib, float* gxb, float* gyb, float* h) {
  using F = typename U::F;
  alignas(64) float keep[U::kLanes];
  // Scharr derivatives are 32x the gradient; lanes outside the window get 0.
  for (int l = 0; l < U::kLanes; ++l) keep[l] = l < valid ? 1.0f / 32 : 0.0f;
  const F m = U::loadu(keep), va = U::set1(a), vb = U::set1(b);
  const uint8_t* r = A.img + static_cast<ptrdiff_t>(iy) * static_cast<ptrdiff_t>(A.img_step) + ix + x;
  const int16_t* d = A.der + static_cast<ptrdiff_t>(iy) * static_cast<ptrdiff_t>(A.der_step) + 2 * (ix + x);
  auto rowAt = [&](const uint8_t* p) {
    const F p0 = U::loadPixels(p), p1 = U::loadPixels(p + 1);
    return U::fmadd(va, U::sub(p1, p0), p0);
  };
  auto derivAt = [&](const int16_t* p, F* gx, F* gy) {
    F x0, y0, x1, y1;
    U::loadDeriv(p, &x0, &y0);
    U::loadDeriv(p + 2, &x1, &y1);
    *gx = U::fmadd(va, U::sub(x1, x0), x0);
    *gy = U::fmadd(va, U::sub(y1, y0), y0);
  };
  F ip = rowAt(r), gxp, gyp;
  derivAt(d, &gxp, &gyp);
  F a11 = U::zero(), a12 = U::zero(), a22 = U::zero();
  for (int y = 0; y < W; ++y) {
    r += A.img_step;
    d += A.der_step;
    const F in = rowAt(r);
    F gxn, gyn;
    derivAt(d, &gxn, &gyn);
    const F v = U::fmadd(vb, U::sub(in, ip), ip);
    const F gx = U::mul(U::fmadd(vb, U::sub(gxn, gxp), gxp), m);
    const F gy = U::mul(U::fmadd(vb, U::sub(gyn, gyp), gyp), m);
    const int o = y * Wp + x;
    U::storeu(Ib + o, v);
    U::storeu(gxb + o, gx);
    U::storeu(gyb + o, gy);
    a11 = U::fmadd(gx, gx, a11);
    a12 = U::fmadd(gx, gy, a12);
    a22 = U::fmadd(gy, gy, a22);
    ip = in, gxp = gxn, gyp = gyn;
  }
  h[0] += U::hsum(a11), h[1] += U::hsum(a12), h[2] += U::hsum(a22);
}

// One chunk of an iteration: adds sum (J - I) gx and sum (J - I) gy over window columns
// [x, x + U::kLanes) to *s, J sampled at (jx + x + a, jy + b).
template <class U>
inline void iterateChunk(const Level& B, int jx, int jy, int W, int Wp, int x, float a, float b,
                         const float* Ib, const float* gxb, const float* gyb, float* s) {
  using F = typename U::F;
  const F va = U::set1(a), vb = U::set1(b);
  const uint8_t* r = B.img + static_cast<ptrdiff_t>(jy) * static_cast<ptrdiff_t>(B.img_step) + jx + x;
  auto rowAt = [&](const uint8_t* p) {
    const F p0 = U::loadPixels(p), p1 = U::loadPixels(p + 1);
    return U::fmadd(va, U::sub(p1, p0), p0);
  };
  F hp = rowAt(r);
  F s1 = U::zero(), s2 = U::zero();
  for (int y = 0; y < W; ++y) {
    r += B.img_step;
    const F hn = rowAt(r);
    const int o = y * Wp + x;
    const F dv = U::sub(U::fmadd(vb, U::sub(hn, hp), hp), U::loadu(Ib + o));
    s1 = U::fmadd(dv, U::loadu(gxb + o), s1);
    s2 = U::fmadd(dv, U::loadu(gyb + o), s2);
    hp = hn;
  }
  s[0] += U::hsum(s1), s[1] += U::hsum(s2);
}

inline bool trackPoint(const Level* from, const Level* to, int max_level, cv::Point2f p0,
                       cv::Point2f* p1, const LkParams& prm, Window* w) {
  constexpr int L = V::kLanes, LT = T::kLanes;
  const int W = w->W;
  // Full V chunks, then one T chunk where the remainder fits it (else one more V chunk).
  const int rem = W % L;
  const bool tail = LT < L && rem > 0 && rem <= LT;
  const int nv = tail ? W / L : (W + L - 1) / L;
  const int xt = nv * L;  // first column of the tail chunk
  const int Wp = xt + (tail ? LT : 0);
  const float half = (W - 1) * 0.5f;
  const float eps2 = static_cast<float>(prm.eps * prm.eps);
  float* Ib = w->I.data();
  float* gxb = w->gx.data();
  float* gyb = w->gy.data();
  bool ok = true;
  cv::Point2f next;
  for (int level = max_level; level >= 0; --level) {
    const Level& A = from[level];
    const Level& B = to[level];
    const float s = 1.0f / static_cast<float>(1 << level);
    const cv::Point2f prev(p0.x * s - half, p0.y * s - half);
    if (level == max_level)
      next = prm.use_initial ? cv::Point2f(p1->x * s, p1->y * s) : cv::Point2f(p0.x * s, p0.y * s);
    else
      next *= 2.0f;
    const int ix = static_cast<int>(std::floor(prev.x)), iy = static_cast<int>(std::floor(prev.y));
    if (ix < -W || ix >= A.cols || iy < -W || iy >= A.rows) {
      if (level == 0) ok = false;
      continue;
    }
    // Template and gradients at the sub-pixel position (one set of weights for the window).
    float h[3] = {0.0f, 0.0f, 0.0f};
    {
      const float a = prev.x - ix, b = prev.y - iy;
      for (int c = 0; c < nv; ++c)
        templateChunk<V>(A, ix, iy, W, Wp, L * c, std::min(L, W - L * c), a, b, Ib, gxb, gyb, h);
      if (tail) templateChunk<T>(A, ix, iy, W, Wp, xt, W - xt, a, b, Ib, gxb, gyb, h);
    }
    const float A11 = h[0], A12 = h[1], A22 = h[2];
    const float D = A11 * A22 - A12 * A12;
    if (!hessianUsable(A11, A12, A22, W * W, prm.min_eig)) {
      if (level == 0) ok = false;
      continue;
    }
    const float inv_d = 1.0f / D;
    next.x -= half, next.y -= half;
    cv::Point2f prev_delta;
    for (int j = 0; j < prm.max_iters; ++j) {
      const int jx = static_cast<int>(std::floor(next.x)), jy = static_cast<int>(std::floor(next.y));
      if (jx < -W || jx >= B.cols || jy < -W || jy >= B.rows) {
        if (level == 0) ok = false;
        break;
      }
      const float a = next.x - jx, b = next.y - jy;
      float sb[2] = {0.0f, 0.0f};
      for (int c = 0; c < nv; ++c) iterateChunk<V>(B, jx, jy, W, Wp, L * c, a, b, Ib, gxb, gyb, sb);
      if (tail) iterateChunk<T>(B, jx, jy, W, Wp, xt, a, b, Ib, gxb, gyb, sb);
      const float b1 = sb[0], b2 = sb[1];
      const cv::Point2f delta((A12 * b2 - A22 * b1) * inv_d, (A12 * b1 - A11 * b2) * inv_d);
      next += delta;
      if (delta.x * delta.x + delta.y * delta.y <= eps2) break;
      if (j > 0 && std::abs(delta.x + prev_delta.x) < 0.01f &&
          std::abs(delta.y + prev_delta.y) < 0.01f) {
        next -= delta * 0.5f;  // oscillating between two positions: take the middle
        break;
      }
      prev_delta = delta;
    }
    next.x += half, next.y += half;
  }
  *p1 = next;
  return ok;
}
