#include "gvio/mapping/photometric_refine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "gvio/mapping/splat_renderer.hpp"

namespace gvio {
namespace {

struct Adam {
  double lr, b1 = 0.9, b2 = 0.999, eps = 1e-8;
  std::vector<double> m, v;
  Adam(double lr_, size_t n) : lr(lr_), m(n, 0.0), v(n, 0.0) {}
  // x -= lr * m_hat / (sqrt(v_hat) + eps) at step t (1-based).
  void step(size_t i, double g, int t, double* x) {
    m[i] = b1 * m[i] + (1.0 - b1) * g;
    v[i] = b2 * v[i] + (1.0 - b2) * g * g;
    const double mh = m[i] / (1.0 - std::pow(b1, t)), vh = v[i] / (1.0 - std::pow(b2, t));
    *x -= lr * mh / (std::sqrt(vh) + eps);
  }
};

}  // namespace

RefineStats refinePhotometric(std::vector<Gaussian>* gaussians,
                              const std::vector<RefineView>& views, const MappingConfig& cfg) {
  RefineStats st;
  if (cfg.photometric_iters <= 0 || views.empty() || gaussians->empty()) return st;
  const size_t n = gaussians->size();
  std::vector<double> c(n), x(n);
  for (size_t i = 0; i < n; ++i) {
    const Gaussian& g = (*gaussians)[i];
    c[i] = std::clamp((intensityFromShDc(g.f_dc[0]) + intensityFromShDc(g.f_dc[1]) +
                       intensityFromShDc(g.f_dc[2])) /
                          3.0,
                      0.0, 1.0);
    x[i] = logit(g.opacity);
  }
  Adam adam_c(cfg.photometric_lr_colour, n), adam_o(cfg.photometric_lr_opacity, n);
  const SplatRenderer renderer(cfg);
  SplatGradients grads;
  double total_ms = 0.0;
  for (int it = 1; it <= cfg.photometric_iters; ++it) {
    const auto t0 = std::chrono::steady_clock::now();
    const RefineView& view = views[(it - 1) % views.size()];
    st.loss.push_back(
        renderer.lossAndGradients(*gaussians, *view.camera, view.T_w_c, view.image, &grads));
    for (size_t i = 0; i < n; ++i) {
      Gaussian& g = (*gaussians)[i];
      adam_c.step(i, grads.d_intensity[i], it, &c[i]);
      c[i] = std::clamp(c[i], 0.0, 1.0);
      // o = sigmoid(x): dL/dx = dL/do o (1 - o).
      adam_o.step(i, grads.d_opacity[i] * g.opacity * (1.0 - g.opacity), it, &x[i]);
      x[i] = std::clamp(x[i], -9.0, 9.0);
      const float dc = shDcFromIntensity(c[i]);
      g.f_dc = {dc, dc, dc};
      g.opacity = sigmoid(x[i]);
    }
    total_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++st.iterations;
  }
  st.mean_iter_ms = total_ms / st.iterations;
  return st;
}

}  // namespace gvio
