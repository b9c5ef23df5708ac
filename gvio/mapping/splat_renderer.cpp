#include "gvio/mapping/splat_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace gvio {
namespace {

struct Splat {
  float u, v;     // projected mean (px)
  float a, b, c;  // conic: inverse 2D covariance [a b; b c]
  float opacity;
  float intensity;
  float depth;
  int x0, y0, x1, y1;  // tile range, inclusive
  uint32_t index;      // into the input Gaussians
};

constexpr float kMinTransmittance = 1e-4f;
constexpr float kMaxAlpha = 0.99f;  // 3DGS: keeps every splat from fully hiding what is behind

bool projectGaussian(const Gaussian& g, const CameraModel& cam, const SE3& T_c_w, const Mat3& R_c_w,
                     const MappingConfig& cfg, int tiles_x, int tiles_y, Splat* s) {
  const Vec3 p_c = T_c_w * g.mean;
  if (p_c.z() < cfg.render_near_m) return false;
  Vec2 uv;
  Mat23 J;
  if (!cam.project(p_c, &uv, &J)) return false;
  // Frustum guard as in 3DGS: the linearisation of the projection is only trusted for centres
  // inside the image enlarged by a margin; beyond, a near Gaussian's footprint explodes.
  const double mx = cfg.render_frustum_margin * cam.width();
  const double my = cfg.render_frustum_margin * cam.height();
  if (uv.x() < -mx || uv.y() < -my || uv.x() > cam.width() - 1 + mx ||
      uv.y() > cam.height() - 1 + my)
    return false;
  const Mat3 cov_c = R_c_w * g.covariance() * R_c_w.transpose();
  Mat2 cov2 = J * cov_c * J.transpose();
  cov2.diagonal().array() += cfg.dilation_px2;
  const double det = cov2.determinant();
  if (!(det > 0.0)) return false;
  // 3 sigma of the major axis bounds the footprint.
  const double mid = 0.5 * (cov2(0, 0) + cov2(1, 1));
  const double lmax = mid + std::sqrt(std::max(0.1, mid * mid - det));
  const double radius = std::ceil(3.0 * std::sqrt(lmax));
  const double t = cfg.tile_px;
  const int x0 = static_cast<int>(std::floor((uv.x() - radius) / t));
  const int x1 = static_cast<int>(std::floor((uv.x() + radius) / t));
  const int y0 = static_cast<int>(std::floor((uv.y() - radius) / t));
  const int y1 = static_cast<int>(std::floor((uv.y() + radius) / t));
  if (x1 < 0 || y1 < 0 || x0 >= tiles_x || y0 >= tiles_y) return false;
  s->u = static_cast<float>(uv.x());
  s->v = static_cast<float>(uv.y());
  s->a = static_cast<float>(cov2(1, 1) / det);
  s->b = static_cast<float>(-cov2(0, 1) / det);
  s->c = static_cast<float>(cov2(0, 0) / det);
  s->opacity = static_cast<float>(g.opacity);
  s->intensity = static_cast<float>(std::clamp(
      (intensityFromShDc(g.f_dc[0]) + intensityFromShDc(g.f_dc[1]) + intensityFromShDc(g.f_dc[2])) /
          3.0,
      0.0, 1.0));
  s->depth = static_cast<float>(p_c.z());
  s->x0 = std::max(x0, 0);
  s->y0 = std::max(y0, 0);
  s->x1 = std::min(x1, tiles_x - 1);
  s->y1 = std::min(y1, tiles_y - 1);
  return true;
}

void compositeTile(const std::vector<Splat>& splats, const std::vector<uint32_t>& list, int tx,
                   int ty, const MappingConfig& cfg, RenderResult* out) {
  const int t = cfg.tile_px;
  const int xe = std::min((tx + 1) * t, out->image.cols);
  const int ye = std::min((ty + 1) * t, out->image.rows);
  const float min_alpha = static_cast<float>(cfg.min_alpha);
  for (int y = ty * t; y < ye; ++y) {
    float* img = out->image.ptr<float>(y);
    float* alp = out->alpha.ptr<float>(y);
    for (int x = tx * t; x < xe; ++x) {
      float T = 1.f, C = 0.f;
      for (uint32_t id : list) {
        const Splat& s = splats[id];
        const float dx = x - s.u, dy = y - s.v;
        const float power = -0.5f * (s.a * dx * dx + 2.f * s.b * dx * dy + s.c * dy * dy);
        if (power > 0.f) continue;
        const float alpha = std::min(kMaxAlpha, s.opacity * std::exp(power));
        if (alpha < min_alpha) continue;
        C += T * alpha * s.intensity;
        T *= 1.f - alpha;
        if (T < kMinTransmittance) break;
      }
      img[x] = C + T * static_cast<float>(cfg.background);
      alp[x] = 1.f - T;
    }
  }
}

struct Binned {
  std::vector<Splat> splats;
  std::vector<std::vector<uint32_t>> tiles;  // per tile, splat ids front to back
  int tiles_x = 0, tiles_y = 0;
};

Binned projectAndBin(const std::vector<Gaussian>& gaussians, const CameraModel& cam,
                     const SE3& T_w_c, const MappingConfig& cfg) {
  Binned b;
  const int t = std::max(cfg.tile_px, 1);
  b.tiles_x = (cam.width() + t - 1) / t;
  b.tiles_y = (cam.height() + t - 1) / t;
  const SE3 T_c_w = T_w_c.inverse();
  const Mat3 R_c_w = T_c_w.rotation();
  b.splats.reserve(gaussians.size() / 2);
  for (size_t i = 0; i < gaussians.size(); ++i) {
    Splat s;
    if (projectGaussian(gaussians[i], cam, T_c_w, R_c_w, cfg, b.tiles_x, b.tiles_y, &s)) {
      s.index = static_cast<uint32_t>(i);
      b.splats.push_back(s);
    }
  }
  // Global depth order, then binning keeps each tile's list sorted front to back.
  std::vector<uint32_t> order(b.splats.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t x, uint32_t y) { return b.splats[x].depth < b.splats[y].depth; });
  b.tiles.resize(static_cast<size_t>(b.tiles_x) * b.tiles_y);
  for (uint32_t id : order) {
    const Splat& s = b.splats[id];
    for (int ty = s.y0; ty <= s.y1; ++ty)
      for (int tx = s.x0; tx <= s.x1; ++tx) b.tiles[ty * b.tiles_x + tx].push_back(id);
  }
  return b;
}

template <class F>
void forTiles(int n, int threads, F&& f) {
  threads = std::max(1, threads);
  auto work = [&](int k) {
    for (int i = k; i < n; i += threads) f(k, i);
  };
  if (threads == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int k = 0; k < threads; ++k) pool.emplace_back(work, k);
    for (auto& th : pool) th.join();
  }
}

// One tile of lossAndGradients: per pixel the forward composite (recording each contributing
// splat's alpha, Gaussian value and transmittance), the residual, then the backward pass.
struct Contribution {
  uint32_t id;
  float alpha, gauss, T;
  bool clamped;
};

// Screen-space gradients per Gaussian, geometry only: dL/du, dL/dv, dL/da, dL/db, dL/dc of the
// centre and the conic [a b; b c].
constexpr int kScreenGrads = 5;

// The forward pass of compositeTile again (the duplicates tool pairs them), recording each
// splat's contribution for the backward pass: compositeTile, the plain rendering path, does
// not pay for the record.
double lossTile(const std::vector<Splat>& splats, const std::vector<uint32_t>& list, int tx, int ty,
                const MappingConfig& cfg, const cv::Mat& target, double norm, RenderResult* out,
                double* d_c, double* d_o, double* d_screen) {
  const int t = cfg.tile_px;
  const int xe = std::min((tx + 1) * t, out->image.cols);
  const int ye = std::min((ty + 1) * t, out->image.rows);
  const float min_alpha = static_cast<float>(cfg.min_alpha);
  const float bg = static_cast<float>(cfg.background);
  const bool u8 = target.type() == CV_8UC1;
  std::vector<Contribution> contrib;
  contrib.reserve(64);
  double loss = 0.0;
  for (int y = ty * t; y < ye; ++y) {
    float* img = out->image.ptr<float>(y);
    float* alp = out->alpha.ptr<float>(y);
    for (int x = tx * t; x < xe; ++x) {
      contrib.clear();
      float T = 1.f, C = 0.f;
      for (uint32_t id : list) {
        const Splat& s = splats[id];
        const float dx = x - s.u, dy = y - s.v;
        const float power = -0.5f * (s.a * dx * dx + 2.f * s.b * dx * dy + s.c * dy * dy);
        if (power > 0.f) continue;
        const float G = std::exp(power);
        const float raw = s.opacity * G;
        const float alpha = std::min(kMaxAlpha, raw);
        if (alpha < min_alpha) continue;
        contrib.push_back({id, alpha, G, T, raw >= kMaxAlpha});
        C += T * alpha * s.intensity;
        T *= 1.f - alpha;
        if (T < kMinTransmittance) break;
      }
      const float value = C + T * bg;  // exactly as compositeTile
      img[x] = value;
      alp[x] = 1.f - T;
      const double I = u8 ? target.ptr<uint8_t>(y)[x] / 255.0 : target.ptr<float>(y)[x];
      const double r = value - I;
      loss += r * r * norm;
      const double dL_dC = 2.0 * r * norm;
      double B = bg;
      for (size_t k = contrib.size(); k-- > 0;) {
        const Contribution& q = contrib[k];
        const Splat& s = splats[q.id];
        d_c[s.index] += dL_dC * q.alpha * q.T;
        if (!q.clamped) {
          const double dL_da = dL_dC * q.T * (s.intensity - B);  // d/d alpha
          d_o[s.index] += dL_da * q.gauss;
          if (d_screen) {
            // alpha = o exp(power): d alpha / d power = alpha.
            const double gp = dL_da * q.alpha;
            const double dx = x - s.u, dy = y - s.v;
            double* g = d_screen + kScreenGrads * static_cast<size_t>(s.index);
            g[0] += gp * (s.a * dx + s.b * dy);  // d power / du (d dx / du = -1)
            g[1] += gp * (s.b * dx + s.c * dy);
            g[2] += gp * (-0.5 * dx * dx);
            g[3] += gp * (-dx * dy);
            g[4] += gp * (-0.5 * dy * dy);
          }
        }
        B = s.intensity * q.alpha + (1.0 - q.alpha) * B;
      }
    }
  }
  return loss;
}

// From one Gaussian's screen-space gradients (centre, conic) to its world mean and covariance.
void backpropProjection(const Gaussian& g, const CameraModel& cam, const SE3& T_c_w,
                        const Mat3& R_c_w, const MappingConfig& cfg, const double* d5,
                        Vec3* d_mean, Mat3* d_cov) {
  const Vec3 p_c = T_c_w * g.mean;
  Vec2 uv;
  Mat23 J;
  cam.project(p_c, &uv, &J);
  const Mat3 C = R_c_w * g.covariance() * R_c_w.transpose();
  Mat2 cov2 = J * C * J.transpose();
  cov2.diagonal().array() += cfg.dilation_px2;
  const Mat2 Q = cov2.inverse();
  // L depends on a = Q00, b = Q01 = Q10, c = Q11: as a symmetric-matrix gradient, b's is halved.
  Mat2 gQ;
  gQ << d5[2], 0.5 * d5[3], 0.5 * d5[3], d5[4];
  const Mat2 gS2 = -Q * gQ * Q;  // dQ = -Q dSigma_2d Q
  *d_cov = R_c_w.transpose() * (J.transpose() * gS2 * J) * R_c_w;
  const Mat23 gJ = 2.0 * gS2 * J * C;  // dSigma_2d = dJ C J^T + J C dJ^T
  Vec3 d_pc = J.transpose() * Vec2(d5[0], d5[1]);
  const double h = 1e-4 * std::max(p_c.z(), 1e-3);
  for (int k = 0; k < 3; ++k) {
    Mat23 Jp, Jm;
    Vec2 tmp;
    cam.project(p_c + h * Vec3::Unit(k), &tmp, &Jp);
    cam.project(p_c - h * Vec3::Unit(k), &tmp, &Jm);
    d_pc(k) += (gJ.array() * (Jp - Jm).array()).sum() / (2.0 * h);
  }
  *d_mean = R_c_w.transpose() * d_pc;
}

}  // namespace

RenderResult SplatRenderer::render(const std::vector<Gaussian>& gaussians, const CameraModel& cam,
                                   const SE3& T_w_c) const {
  RenderResult out;
  out.image = cv::Mat(cam.height(), cam.width(), CV_32FC1, cv::Scalar(cfg_.background));
  out.alpha = cv::Mat::zeros(cam.height(), cam.width(), CV_32FC1);
  const Binned b = projectAndBin(gaussians, cam, T_w_c, cfg_);
  out.splats = static_cast<int>(b.splats.size());
  for (const auto& l : b.tiles) out.tile_entries += static_cast<int64_t>(l.size());
  forTiles(b.tiles_x * b.tiles_y, cfg_.render_threads, [&](int, int i) {
    compositeTile(b.splats, b.tiles[i], i % b.tiles_x, i / b.tiles_x, cfg_, &out);
  });
  return out;
}

double SplatRenderer::lossAndGradients(const std::vector<Gaussian>& gaussians,
                                       const CameraModel& cam, const SE3& T_w_c,
                                       const cv::Mat& target, SplatGradients* grads,
                                       RenderResult* rendered) const {
  if (target.rows != cam.height() || target.cols != cam.width() ||
      (target.type() != CV_8UC1 && target.type() != CV_32FC1))
    throw std::invalid_argument(
        "lossAndGradients: target must be CV_8UC1/CV_32FC1 of the camera's size");
  RenderResult out;
  out.image = cv::Mat(cam.height(), cam.width(), CV_32FC1, cv::Scalar(cfg_.background));
  out.alpha = cv::Mat::zeros(cam.height(), cam.width(), CV_32FC1);
  const Binned b = projectAndBin(gaussians, cam, T_w_c, cfg_);
  out.splats = static_cast<int>(b.splats.size());
  for (const auto& l : b.tiles) out.tile_entries += static_cast<int64_t>(l.size());
  const int threads = std::max(1, cfg_.render_threads);
  const size_t n = gaussians.size();
  std::vector<std::vector<double>> dc(threads, std::vector<double>(n, 0.0));
  std::vector<std::vector<double>> dop(threads, std::vector<double>(n, 0.0));
  std::vector<std::vector<double>> dscr(grads->geometry ? threads : 0,
                                        std::vector<double>(kScreenGrads * n, 0.0));
  std::vector<double> loss(threads, 0.0);
  const double norm = 1.0 / (static_cast<double>(cam.width()) * cam.height());
  forTiles(b.tiles_x * b.tiles_y, threads, [&](int k, int i) {
    loss[k] += lossTile(b.splats, b.tiles[i], i % b.tiles_x, i / b.tiles_x, cfg_, target, norm,
                        &out, dc[k].data(), dop[k].data(),
                        grads->geometry ? dscr[k].data() : nullptr);
  });
  for (int k = 1; k < threads; ++k) {
    for (size_t i = 0; i < n; ++i) {
      dc[0][i] += dc[k][i];
      dop[0][i] += dop[k][i];
    }
    if (grads->geometry)
      for (size_t i = 0; i < kScreenGrads * n; ++i) dscr[0][i] += dscr[k][i];
  }
  grads->d_intensity = std::move(dc[0]);
  grads->d_opacity = std::move(dop[0]);
  if (grads->geometry) {
    grads->d_mean.assign(n, Vec3::Zero());
    grads->d_cov.assign(n, Mat3::Zero());
    const SE3 T_c_w = T_w_c.inverse();
    const Mat3 R_c_w = T_c_w.rotation();
    const std::vector<double>& d = dscr[0];
    forTiles(static_cast<int>(b.splats.size()), threads, [&](int, int j) {
      const uint32_t i = b.splats[j].index;
      const double* d5 = d.data() + kScreenGrads * static_cast<size_t>(i);
      if (d5[0] == 0.0 && d5[1] == 0.0 && d5[2] == 0.0 && d5[3] == 0.0 && d5[4] == 0.0) return;
      backpropProjection(gaussians[i], cam, T_c_w, R_c_w, cfg_, d5, &grads->d_mean[i],
                         &grads->d_cov[i]);
    });
  }
  if (rendered) *rendered = std::move(out);
  double total = 0.0;
  for (double l : loss) total += l;
  return total;
}

}  // namespace gvio
