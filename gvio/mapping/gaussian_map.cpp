#include "gvio/mapping/gaussian_map.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace gvio {

Vec3 MapEntry::mean() const { return info.ldlt().solve(eta); }
Mat3 MapEntry::covariance() const { return info.ldlt().solve(Mat3::Identity()); }

CovarianceMode parseCovarianceMode(const std::string& name) {
  if (name == "uncertainty") return CovarianceMode::kUncertainty;
  if (name == "isotropic") return CovarianceMode::kIsotropic;
  if (name == "footprint") return CovarianceMode::kFootprint;
  throw std::invalid_argument("mapping.covariance_mode: unknown mode '" + name +
                              "' (expected uncertainty, isotropic or footprint)");
}

GaussianMap::GaussianMap(const MappingConfig& cfg)
    : cfg_(cfg), mode_(parseCovarianceMode(cfg.covariance_mode)) {
  if (!(cfg.voxel_m > 0.0)) throw std::invalid_argument("mapping.voxel_m must be > 0");
}

int64_t GaussianMap::voxelKey(const Vec3& p) const {
  // 21 bits per axis: +-1e6 voxels (20 km at 2 cm) around the origin.
  auto idx = [&](double x) {
    const int64_t i = static_cast<int64_t>(std::floor(x / cfg_.voxel_m)) + (int64_t{1} << 20);
    return std::clamp<int64_t>(i, 0, (int64_t{1} << 21) - 1);
  };
  return (idx(p.x()) << 42) | (idx(p.y()) << 21) | idx(p.z());
}

void GaussianMap::insert(const MapSample& s) {
  Mat3 info;
  if (mode_ == CovarianceMode::kUncertainty) {
    // Samples fused in one voxel are different surface points, not repeated measurements of
    // one: their spread inside the voxel (uniform, variance v^2/12 per axis) is added, or two
    // thin ray-aligned ellipsoids from neighbouring pixels would "intersect" far off the surface.
    const double spread2 = cfg_.voxel_m * cfg_.voxel_m / 12.0;
    info = (s.cov_w + spread2 * Mat3::Identity()).ldlt().solve(Mat3::Identity());
    info = 0.5 * (info + info.transpose());
  } else {
    info = Mat3::Identity() / (cfg_.fixed_scale_m * cfg_.fixed_scale_m);
  }
  if (!info.allFinite() || !s.p_w.allFinite()) return;
  const int64_t key = voxelKey(s.p_w);
  auto [it, inserted] = index_.emplace(key, static_cast<uint32_t>(entries_.size()));
  if (inserted) {
    entries_.emplace_back();
    entries_.back().key = key;
    entries_.back().keyframe = s.keyframe;
  } else {
    ++fused_;
  }
  MapEntry& e = entries_[it->second];
  e.info += info;
  e.eta += info * s.p_w;
  e.intensity_sum += s.intensity;
  e.sigma_hat_sum += s.sigma_hat;
  e.footprint_sum += s.footprint_m;
  ++e.count;
}

int GaussianMap::enforceLimit() {
  const size_t cap = static_cast<size_t>(std::max(cfg_.max_gaussians, 0));
  if (entries_.size() <= cap) return 0;
  // Information content of a Gaussian ~ log det Lambda (its negative entropy up to constants).
  std::vector<double> score(entries_.size());
  for (size_t i = 0; i < entries_.size(); ++i) score[i] = std::log(entries_[i].info.determinant());
  std::vector<uint32_t> order(entries_.size());
  std::iota(order.begin(), order.end(), 0u);
  std::nth_element(order.begin(), order.begin() + cap, order.end(),
                   [&](uint32_t a, uint32_t b) { return score[a] > score[b]; });
  order.resize(cap);
  std::sort(order.begin(), order.end());  // keep insertion order (deterministic output)
  std::vector<MapEntry> kept;
  kept.reserve(cap);
  for (uint32_t i : order) kept.push_back(entries_[i]);
  const int dropped = static_cast<int>(entries_.size() - cap);
  dropped_ += dropped;
  entries_.swap(kept);
  index_.clear();
  for (size_t i = 0; i < entries_.size(); ++i)
    index_.emplace(entries_[i].key, static_cast<uint32_t>(i));
  return dropped;
}

Gaussian GaussianMap::toGaussian(const MapEntry& e) const {
  Gaussian g;
  g.mean = e.mean();
  const double n = std::max(e.count, 1);
  const double footprint = cfg_.footprint_k * e.footprint_sum / n;
  const float dc = shDcFromIntensity(e.intensity_sum / n);
  g.f_dc = {dc, dc, dc};
  g.opacity = cfg_.opacity_max;
  if (mode_ == CovarianceMode::kUncertainty) {
    // Eq. 13's covariance of the fused point plus the sample's surface patch (footprint).
    const Mat3 cov = e.covariance() + footprint * footprint * Mat3::Identity();
    covarianceToScaleRotation(cov, cfg_.min_scale_m, cfg_.max_scale_m, &g.scale, &g.rotation);
    // Confidence: the matcher's normalized uncertainty (0 = sure) lowers the opacity.
    g.opacity = std::clamp(cfg_.opacity_max * (1.0 - e.sigma_hat_sum / n), cfg_.opacity_min,
                           cfg_.opacity_max);
  } else {
    const double s = mode_ == CovarianceMode::kIsotropic ? cfg_.fixed_scale_m : footprint;
    g.scale = Vec3::Constant(std::clamp(s, cfg_.min_scale_m, cfg_.max_scale_m));
    g.rotation = Quat::Identity();
  }
  return g;
}

std::vector<Gaussian> GaussianMap::gaussians() const {
  std::vector<Gaussian> out;
  out.reserve(entries_.size());
  for (const MapEntry& e : entries_) out.push_back(toGaussian(e));
  return out;
}

std::vector<Mat3> GaussianMap::meanCovariances() const {
  std::vector<Mat3> out;
  out.reserve(entries_.size());
  const bool footprint = cfg_.photometric_mean_prior_cov == "footprint";
  for (const MapEntry& e : entries_) {
    if (mode_ != CovarianceMode::kUncertainty) {
      out.push_back(toGaussian(e).covariance());
      continue;
    }
    Mat3 c = e.covariance();
    if (footprint) {
      const double f = cfg_.footprint_k * e.footprint_sum / std::max(e.count, 1);
      c += f * f * Mat3::Identity();  // the surface patch the Gaussian stands for (toGaussian)
    }
    out.push_back(c);
  }
  return out;
}

}  // namespace gvio
