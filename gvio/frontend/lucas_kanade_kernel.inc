// The Lucas-Kanade kernel of lucas_kanade.cpp, the one source of every version: included
// once per instruction set (portable with one-float "vectors"; AVX2 and AVX-512 inside
// `#pragma GCC target` regions), each time in a namespace that defines the vector traits V:
//   V::kLanes, V::F (float vector), V::set1, V::zero, V::loadu, V::storeu, V::sub, V::mul,
//   V::fmadd, V::hsum, V::loadPixels (kLanes uint8 -> float),
//   V::loadDeriv (kLanes (gx, gy) int16 pairs -> two float vectors).
// The window rows are processed in chunks of kLanes pixels; rows are padded to
// Wp = kLanes * ceil(W / kLanes) lanes whose template gradients are zeroed, so those lanes add
// nothing to the sums. A window read reaches Wp pixels right of its left edge, so the pyramids
// need that much padding (lkPaddingFor).

inline bool trackPoint(const Level* from, const Level* to, int max_level, cv::Point2f p0,
                       cv::Point2f* p1, const LkParams& prm, Window* w) {
  constexpr int L = V::kLanes;
  const int W = w->W, Wp = (W + L - 1) / L * L, C = Wp / L;
  const float half = (W - 1) * 0.5f;
  const float eps2 = static_cast<float>(prm.eps * prm.eps);
  float* Ib = w->I.data();
  float* gxb = w->gx.data();
  float* gyb = w->gy.data();
  // 1 for the lanes of the last chunk inside the window, 0 beyond.
  alignas(64) float keep[L];
  for (int l = 0; l < L; ++l) keep[l] = (Wp - L + l) < W ? 1.0f : 0.0f;
  const typename V::F tail = V::loadu(keep);
  const typename V::F scharr = V::set1(1.0f / 32);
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
    typename V::F a11 = V::zero(), a12 = V::zero(), a22 = V::zero();
    {
      const float a = prev.x - ix, b = prev.y - iy;
      const typename V::F w00 = V::set1((1 - a) * (1 - b)), w01 = V::set1(a * (1 - b)),
                          w10 = V::set1((1 - a) * b), w11 = V::set1(a * b);
      for (int y = 0; y < W; ++y) {
        const uint8_t* r0 = A.img + static_cast<ptrdiff_t>(iy + y) * static_cast<ptrdiff_t>(A.img_step) + ix;
        const uint8_t* r1 = r0 + A.img_step;
        const int16_t* d0 = A.der + static_cast<ptrdiff_t>(iy + y) * static_cast<ptrdiff_t>(A.der_step) + 2 * ix;
        const int16_t* d1 = d0 + A.der_step;
        for (int c = 0; c < C; ++c) {
          const int x = L * c;
          typename V::F v = V::mul(w00, V::loadPixels(r0 + x));
          v = V::fmadd(w01, V::loadPixels(r0 + x + 1), v);
          v = V::fmadd(w10, V::loadPixels(r1 + x), v);
          v = V::fmadd(w11, V::loadPixels(r1 + x + 1), v);
          typename V::F x00, y00, x01, y01, x10, y10, x11, y11;
          V::loadDeriv(d0 + 2 * x, &x00, &y00);
          V::loadDeriv(d0 + 2 * x + 2, &x01, &y01);
          V::loadDeriv(d1 + 2 * x, &x10, &y10);
          V::loadDeriv(d1 + 2 * x + 2, &x11, &y11);
          typename V::F gx = V::fmadd(w11, x11, V::fmadd(w10, x10, V::fmadd(w01, x01, V::mul(w00, x00))));
          typename V::F gy = V::fmadd(w11, y11, V::fmadd(w10, y10, V::fmadd(w01, y01, V::mul(w00, y00))));
          gx = V::mul(gx, scharr);  // Scharr derivatives are 32x the gradient
          gy = V::mul(gy, scharr);
          if (c == C - 1) gx = V::mul(gx, tail), gy = V::mul(gy, tail);
          const int o = y * Wp + x;
          V::storeu(Ib + o, v);
          V::storeu(gxb + o, gx);
          V::storeu(gyb + o, gy);
          a11 = V::fmadd(gx, gx, a11);
          a12 = V::fmadd(gx, gy, a12);
          a22 = V::fmadd(gy, gy, a22);
        }
      }
    }
    const float A11 = V::hsum(a11), A12 = V::hsum(a12), A22 = V::hsum(a22);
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
      const typename V::F w00 = V::set1((1 - a) * (1 - b)), w01 = V::set1(a * (1 - b)),
                          w10 = V::set1((1 - a) * b), w11 = V::set1(a * b);
      typename V::F s1 = V::zero(), s2 = V::zero();
      for (int y = 0; y < W; ++y) {
        const uint8_t* r0 = B.img + static_cast<ptrdiff_t>(jy + y) * static_cast<ptrdiff_t>(B.img_step) + jx;
        const uint8_t* r1 = r0 + B.img_step;
        for (int c = 0; c < C; ++c) {
          const int x = L * c, o = y * Wp + x;
          typename V::F v = V::mul(w00, V::loadPixels(r0 + x));
          v = V::fmadd(w01, V::loadPixels(r0 + x + 1), v);
          v = V::fmadd(w10, V::loadPixels(r1 + x), v);
          v = V::fmadd(w11, V::loadPixels(r1 + x + 1), v);
          const typename V::F d = V::sub(v, V::loadu(Ib + o));
          s1 = V::fmadd(d, V::loadu(gxb + o), s1);
          s2 = V::fmadd(d, V::loadu(gyb + o), s2);
        }
      }
      const float b1 = V::hsum(s1), b2 = V::hsum(s2);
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
