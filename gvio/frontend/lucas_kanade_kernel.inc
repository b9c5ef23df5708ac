// The Lucas-Kanade kernel of lucas_kanade.cpp, the one source of every version: included
// once per instruction set (portable with one-float "vectors"; AVX2 and AVX-512 inside
// `#pragma GCC target` regions), each time in a namespace that defines the vector traits V
// and T (the traits of a narrower tail chunk; T = V where there is none):
//   kLanes, F (float vector), set1, zero, loadu, storeu, add, sub, mul, fmadd, hsum,
//   loadPixels (kLanes uint8 -> float).
// A window row is cut into chunks of V::kLanes pixels, the last one of T::kLanes pixels where
// the remainder fits it (21 px with AVX-512: 16 + 8 lanes instead of 16 + 16). Chunk lanes
// beyond the window get zero template gradients, so they add nothing to the sums.
//
// The template's gradients are OpenCV's (Scharr / 32), but computed on the interpolated
// patch instead of interpolated from a derivative image: both filters are linear and
// shift-invariant, so the two orders give the same values inside the image (up to float
// rounding), and the pyramid needs no derivative images, whose reads missed the cache.
// Bilinear interpolation is done separably: each image row is interpolated along x once and
// every output row blends two such rows along y.
//
// Reads: the patch spans rows iy - 1 ... iy + W + 1 and columns ix - 1 ... ix - 1 + Pp
// (Pp: the chunk widths covering W + 2 columns, at most 16 * ceil((W + 2) / 16)), with
// -W <= ix, iy < cols, rows; hence the padding lkPaddingFor.

// One chunk of the patch: P[y][x ...] for patch rows y = 0 ... W + 1 (window rows -1 ... W)
// and columns [x, x + U::kLanes) (window columns x - 1 ...), sampled at (ix + a, iy + b).
template <class U>
inline void patchChunk(const Level& A, int ix, int iy, int W, int stride, int x, float a, float b,
                       float* P) {
  using F = typename U::F;
  const F va = U::set1(a), vb = U::set1(b);
  const uint8_t* r =
      A.img + static_cast<ptrdiff_t>(iy - 1) * static_cast<ptrdiff_t>(A.img_step) + ix - 1 + x;
  auto rowAt = [&](const uint8_t* q) {
    const F p0 = U::loadPixels(q), p1 = U::loadPixels(q + 1);
    return U::fmadd(va, U::sub(p1, p0), p0);
  };
  F hp = rowAt(r);
  for (int y = 0; y < W + 2; ++y) {
    r += A.img_step;
    const F hn = rowAt(r);
    U::storeu(P + y * stride + x, U::fmadd(vb, U::sub(hn, hp), hp));
    hp = hn;
  }
}

// One chunk of the template: I, gx, gy of window columns [x, x + U::kLanes) from the patch
// (Scharr: gx = [3 10 3]^T [-1 0 1] / 32, gy its transpose), and the chunk's gradient
// products added to h (A11, A12, A22). `valid`: lanes inside the window.
template <class U>
inline void templateChunk(const float* P, int W, int stride, int x, int valid, float* Ib,
                          float* gxb, float* gyb, float* h, float* t) {
  using F = typename U::F;
  alignas(64) float keep[U::kLanes];
  for (int l = 0; l < U::kLanes; ++l) keep[l] = l < valid ? 1.0f / 32 : 0.0f;
  const F m = U::loadu(keep), three = U::set1(3.0f), ten = U::set1(10.0f);
  const F inside = U::loadu(kLaneMask + 16 - valid);
  F t0 = U::zero(), t1 = U::zero(), t2 = U::zero();
  // Per patch row: the x-difference D and the x-smoothing S at the chunk's columns; returns
  // the pixels themselves (the template row).
  auto rowAt = [&](int y, F* D, F* S) {
    const float* q = P + y * stride + x;  // patch column x = window column x - 1
    const F l = U::loadu(q), c = U::loadu(q + 1), r = U::loadu(q + 2);
    *D = U::sub(r, l);
    *S = U::fmadd(ten, c, U::mul(three, U::add(l, r)));
    return c;
  };
  F D0, S0, D1, S1;
  rowAt(0, &D0, &S0);
  F C1 = rowAt(1, &D1, &S1);
  F a11 = U::zero(), a12 = U::zero(), a22 = U::zero();
  for (int y = 0; y < W; ++y) {
    F D2, S2;
    const F C2 = rowAt(y + 2, &D2, &S2);
    const F gx = U::mul(U::fmadd(ten, D1, U::mul(three, U::add(D0, D2))), m);
    const F gy = U::mul(U::sub(S2, S0), m);
    const int o = y * stride + x;
    U::storeu(Ib + o, C1);
    U::storeu(gxb + o, gx);
    U::storeu(gyb + o, gy);
    a11 = U::fmadd(gx, gx, a11);
    a12 = U::fmadd(gx, gy, a12);
    a22 = U::fmadd(gy, gy, a22);
    t0 = U::fmadd(C1, inside, t0);
    t1 = U::fmadd(C1, gx, t1);
    t2 = U::fmadd(C1, gy, t2);
    D0 = D1, S0 = S1, D1 = D2, S1 = S2, C1 = C2;
  }
  h[0] += U::hsum(a11), h[1] += U::hsum(a12), h[2] += U::hsum(a22);
  t[0] += U::hsum(t0), t[1] += U::hsum(t1), t[2] += U::hsum(t2);
}

// One chunk of an iteration over window columns [x, x + U::kLanes), J sampled at
// (jx + x + a, jy + b): adds sum (J - I) gx and sum (J - I) gy to s[0], s[1] and, for gain
// compensation, sum J gx, sum J gy and sum J (lanes inside the window, `valid`) to s[2..4].
template <class U>
inline void iterateChunk(const Level& B, int jx, int jy, int W, int stride, int x, int valid,
                         float a, float b, const float* Ib, const float* gxb, const float* gyb,
                         bool gain, float* s) {
  using F = typename U::F;
  const F va = U::set1(a), vb = U::set1(b);
  const uint8_t* r =
      B.img + static_cast<ptrdiff_t>(jy) * static_cast<ptrdiff_t>(B.img_step) + jx + x;
  auto rowAt = [&](const uint8_t* p) {
    const F p0 = U::loadPixels(p), p1 = U::loadPixels(p + 1);
    return U::fmadd(va, U::sub(p1, p0), p0);
  };
  F hp = rowAt(r);
  F s1 = U::zero(), s2 = U::zero();
  if (gain) {
    const F inside = U::loadu(kLaneMask + 16 - valid);
    F s0 = U::zero();
    for (int y = 0; y < W; ++y) {
      r += B.img_step;
      const F hn = rowAt(r);
      const int o = y * stride + x;
      const F J = U::fmadd(vb, U::sub(hn, hp), hp);
      s0 = U::fmadd(J, inside, s0);
      s1 = U::fmadd(J, U::loadu(gxb + o), s1);
      s2 = U::fmadd(J, U::loadu(gyb + o), s2);
      hp = hn;
    }
    s[2] += U::hsum(s1), s[3] += U::hsum(s2), s[4] += U::hsum(s0);
    return;
  }
  for (int y = 0; y < W; ++y) {
    r += B.img_step;
    const F hn = rowAt(r);
    const int o = y * stride + x;
    const F dv = U::sub(U::fmadd(vb, U::sub(hn, hp), hp), U::loadu(Ib + o));
    s1 = U::fmadd(dv, U::loadu(gxb + o), s1);
    s2 = U::fmadd(dv, U::loadu(gyb + o), s2);
    hp = hn;
  }
  s[0] += U::hsum(s1), s[1] += U::hsum(s2);
}

// The mismatch vector b = sum (J - I) (gx, gy) of the window at (jx + a, jy + b) in B, into
// sb[0..1]; with gain compensation the residual is alpha J - I with alpha = sum I / sum J (the
// window's gain change removed; t: sum I, sum I gx, sum I gy of the template).
inline void windowResidual(const Level& B, int jx, int jy, float a, float b, int W, int stride,
                           int nv, bool tail, int xt, const float* Ib, const float* gxb,
                           const float* gyb, bool gain, const float* t, float* sb) {
  constexpr int L = V::kLanes;
  for (int c = 0; c < nv; ++c)
    iterateChunk<V>(B, jx, jy, W, stride, L * c, std::min(L, W - L * c), a, b, Ib, gxb, gyb, gain,
                    sb);
  if (tail) iterateChunk<T>(B, jx, jy, W, stride, xt, W - xt, a, b, Ib, gxb, gyb, gain, sb);
  if (gain) {
    const float alpha = sb[4] > 1e-3f * static_cast<float>(W * W) ? t[0] / sb[4] : 1.0f;
    sb[0] = alpha * sb[2] - t[1];
    sb[1] = alpha * sb[3] - t[2];
  }
}

inline bool trackPoint(const Level* from, const Level* to, int max_level, cv::Point2f p0,
                       cv::Point2f* p1, const LkParams& prm, Window* w) {
  constexpr int L = V::kLanes, LT = T::kLanes;
  const int W = w->W, stride = w->stride;
  // Chunks of a row of n columns: full V chunks, then one T chunk where the remainder fits it
  // (else one more V chunk). The window: W columns; the patch: W + 2.
  auto hasTail = [&](int n) { return LT < L && n % L > 0 && n % L <= LT; };
  auto fullChunks = [&](int n) { return hasTail(n) ? n / L : (n + L - 1) / L; };
  const bool tail = hasTail(W), ptail = hasTail(W + 2);
  const int nv = fullChunks(W), pnv = fullChunks(W + 2);
  const int xt = nv * L;  // first column of the window's tail chunk
  const float half = (W - 1) * 0.5f;
  const float eps2 = static_cast<float>(prm.eps * prm.eps);
  float* P = w->P.data();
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
    float t[3] = {0.0f, 0.0f, 0.0f};  // sum I, sum I gx, sum I gy (gain compensation)
    {
      const float a = prev.x - ix, b = prev.y - iy;
      for (int c = 0; c < pnv; ++c) patchChunk<V>(A, ix, iy, W, stride, L * c, a, b, P);
      if (ptail) patchChunk<T>(A, ix, iy, W, stride, pnv * L, a, b, P);
      for (int c = 0; c < nv; ++c)
        templateChunk<V>(P, W, stride, L * c, std::min(L, W - L * c), Ib, gxb, gyb, h, t);
      if (tail) templateChunk<T>(P, W, stride, xt, W - xt, Ib, gxb, gyb, h, t);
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
      const int jx = static_cast<int>(std::floor(next.x)),
                jy = static_cast<int>(std::floor(next.y));
      if (jx < -W || jx >= B.cols || jy < -W || jy >= B.rows) {
        if (level == 0) ok = false;
        break;
      }
      const float a = next.x - jx, b = next.y - jy;
      float sb[5] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
      windowResidual(B, jx, jy, a, b, W, stride, nv, tail, xt, Ib, gxb, gyb, prm.gain_compensation,
                     t, sb);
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
