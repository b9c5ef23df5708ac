#include "gvio/mapping/photometric_refine.hpp"

#include <Eigen/Cholesky>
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

// The means' parameterisation: mean = mean_0 + L z, Sigma_0 = L L^T.
struct MeanState {
  std::vector<Vec3> mean0, z;
  std::vector<Mat3> L;  // zero where Sigma_0 is not positive definite (that mean stays fixed)
};

MeanState initMeans(const std::vector<Gaussian>& gs, const std::vector<Mat3>* prior_cov) {
  MeanState s;
  const size_t n = gs.size();
  s.mean0.resize(n);
  s.z.assign(n, Vec3::Zero());
  s.L.assign(n, Mat3::Zero());
  for (size_t i = 0; i < n; ++i) {
    s.mean0[i] = gs[i].mean;
    const Mat3 S = prior_cov ? (*prior_cov)[i] : gs[i].covariance();
    const Eigen::LLT<Mat3> llt(0.5 * (S + S.transpose()));
    if (llt.info() == Eigen::Success && S.allFinite()) s.L[i] = llt.matrixL();
  }
  return s;
}

// One Adam step on Gaussian i's mean (through z, mean = mean_0 + L z), with the prior's pull
// towards mean_0 (weight prior_w) and the optional gate on |z|^2.
void stepMean(size_t i, const Vec3& d_mean, double prior_w, double gate, bool metric, int it,
              Adam* adam_z, MeanState* state, Gaussian* gaussian) {
  MeanState& ms = *state;
  Gaussian& g = *gaussian;
  if (metric) {
    // Adam on the mean (m); the prior's gradient is 2 lambda / N_px Sigma_0^-1 (mean -
    // mean_0) = 2 lambda / N_px L^-T z.
    const auto Lt = ms.L[i].transpose().triangularView<Eigen::Upper>();
    const Vec3 gm = d_mean + 2.0 * prior_w * Vec3(Lt.solve(ms.z[i]));
    Vec3 d = g.mean - ms.mean0[i];
    for (int k = 0; k < 3; ++k) adam_z->step(3 * i + k, gm(k), it, &d(k));
    ms.z[i] = ms.L[i].triangularView<Eigen::Lower>().solve(d);
  } else {
    // dL/dz = L^T dL/dmean + 2 lambda / N_px z.
    const Vec3 gz = ms.L[i].transpose() * d_mean + 2.0 * prior_w * ms.z[i];
    for (int k = 0; k < 3; ++k) adam_z->step(3 * i + k, gz(k), it, &ms.z[i](k));
  }
  const double d2 = ms.z[i].squaredNorm();
  if (gate > 0.0 && d2 > gate) ms.z[i] *= std::sqrt(gate / d2);
  g.mean = ms.mean0[i] + ms.L[i] * ms.z[i];
}

// One Adam step on Gaussian i's log-scales (clamped to [log_min, log_max]) and rotation.
void stepShape(size_t i, const Mat3& d_cov, double log_min, double log_max, int it, Adam* adam_l,
               Adam* adam_r, Gaussian* gaussian) {
  Gaussian& g = *gaussian;
  Vec3 d_log_scale, d_theta;
  covarianceGradientToScaleRotation(g.scale, g.rotation, d_cov, &d_log_scale, &d_theta);
  Vec3 step = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    double l = std::log(g.scale(k));
    adam_l->step(3 * i + k, d_log_scale(k), it, &l);
    g.scale(k) = std::exp(std::clamp(l, log_min, log_max));
    adam_r->step(3 * i + k, d_theta(k), it, &step(k));
  }
  g.rotation = (g.rotation * so3::expQuat(step)).normalized();
}

}  // namespace

RefineStats refinePhotometric(std::vector<Gaussian>* gaussians,
                              const std::vector<RefineView>& views, const MappingConfig& cfg,
                              const std::vector<Mat3>* prior_cov) {
  validateMappingConfig(cfg);
  RefineStats st;
  if (cfg.photometric_iters <= 0 || views.empty() || gaussians->empty()) return st;
  const size_t n = gaussians->size();
  if (prior_cov && prior_cov->size() != n)
    throw std::invalid_argument("refinePhotometric: one prior covariance per Gaussian expected");
  const bool means = cfg.photometric_params != "appearance";
  const bool shape = cfg.photometric_params == "all";
  const bool metric = cfg.photometric_mean_space == "metric";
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
  MeanState ms;
  if (means) ms = initMeans(*gaussians, prior_cov);
  Adam adam_z(cfg.photometric_lr_mean, means ? 3 * n : 0);
  Adam adam_l(cfg.photometric_lr_scale, shape ? 3 * n : 0);
  Adam adam_r(cfg.photometric_lr_rotation, shape ? 3 * n : 0);
  const double log_min = std::log(cfg.min_scale_m), log_max = std::log(cfg.max_scale_m);
  const double gate = cfg.photometric_mean_gate;
  const SplatRenderer renderer(cfg);
  SplatGradients grads;
  grads.geometry = means;
  double total_ms = 0.0;
  for (int it = 1; it <= cfg.photometric_iters; ++it) {
    const auto t0 = std::chrono::steady_clock::now();
    const RefineView& view = views[(it - 1) % views.size()];
    st.loss.push_back(
        renderer.lossAndGradients(*gaussians, *view.camera, view.T_w_c, view.image, &grads));
    const double prior_w =
        cfg.photometric_mean_prior / (double(view.camera->width()) * view.camera->height());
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
      if (means && !ms.L[i].isZero())
        stepMean(i, grads.d_mean[i], prior_w, gate, metric, it, &adam_z, &ms, &g);
      if (shape) stepShape(i, grads.d_cov[i], log_min, log_max, it, &adam_l, &adam_r, &g);
    }
    total_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++st.iterations;
  }
  st.mean_iter_ms = total_ms / st.iterations;
  if (means) {
    for (size_t i = 0; i < n; ++i) {
      const double d2 = ms.z[i].squaredNorm();
      st.mean_shift_m += ((*gaussians)[i].mean - ms.mean0[i]).norm() / n;
      st.mean_d2 += d2 / n;
      st.at_gate += (gate > 0.0 && d2 >= gate * (1.0 - 1e-9)) ? 1.0 / n : 0.0;
    }
  }
  return st;
}

ScaledCamera::ScaledCamera(const CameraModel& base, double scale)
    : CameraModel(std::max(1, static_cast<int>(std::lround(base.width() * scale))),
                  std::max(1, static_cast<int>(std::lround(base.height() * scale)))),
      base_(base.clone()),
      scale_(scale) {
  if (!(scale > 0.0)) throw std::invalid_argument("ScaledCamera: scale must be > 0");
}

bool ScaledCamera::project(const Vec3& p_c, Vec2* uv, Mat23* J) const {
  Vec2 b;
  if (!base_->project(p_c, &b, J)) return false;
  *uv = scale_ * (b + Vec2::Constant(0.5)) - Vec2::Constant(0.5);
  if (J) *J *= scale_;
  return true;
}

bool ScaledCamera::unproject(const Vec2& uv, Vec3* bearing) const {
  return base_->unproject((uv + Vec2::Constant(0.5)) / scale_ - Vec2::Constant(0.5), bearing);
}

std::vector<double> ScaledCamera::params() const {
  std::vector<double> p = {scale_};
  const std::vector<double> b = base_->params();
  p.insert(p.end(), b.begin(), b.end());
  return p;
}

std::unique_ptr<CameraModel> ScaledCamera::clone() const {
  return std::make_unique<ScaledCamera>(*base_, scale_);
}

}  // namespace gvio
