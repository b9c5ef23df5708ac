#pragma once
// The map: triangulated samples fused in a voxel hash so that it stays bounded.
//   uncertainty mode: information fusion (Lambda = sum Lambda_i, mean = Lambda^-1 sum
//     Lambda_i p_i), i.e. the product of the samples' Gaussians, Lambda_i = (Sigma_i +
//     v^2/12 I)^-1 with Sigma_i of eq. 13 and v^2/12 the spread of points inside a voxel of side v;
//   isotropic / footprint modes (baselines): every sample weighs the same (plain average).
// Beyond max_gaussians the least informative entries (smallest log det Lambda) are dropped.
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "gvio/core/lie.hpp"
#include "gvio/mapping/gaussian.hpp"
#include "gvio/mapping/mapping_config.hpp"

namespace gvio {

// One triangulated point of one keyframe, in the world frame.
struct MapSample {
  Vec3 p_w = Vec3::Zero();
  Mat3 cov_w = Mat3::Identity();  // eq. 13
  double intensity = 0.5;         // gray in [0,1]
  double sigma_hat = 0.0;         // normalized matcher uncertainty at the sample
  double footprint_m = 0.01;      // stride * depth / focal: the surface patch it stands for
  int keyframe = 0;
};

struct MapEntry {
  Mat3 info = Mat3::Zero();  // sum of the fused samples' information matrices
  Vec3 eta = Vec3::Zero();   // sum of Lambda_i p_i
  double intensity_sum = 0.0;
  double sigma_hat_sum = 0.0;
  double footprint_sum = 0.0;
  int count = 0;
  int keyframe = 0;  // the keyframe of the first sample (for evaluation against its depth)
  int64_t key = 0;
  Vec3 mean() const;
  Mat3 covariance() const;  // info^-1
};

enum class CovarianceMode { kUncertainty, kIsotropic, kFootprint };
// "uncertainty" | "isotropic" | "footprint"; throws std::invalid_argument otherwise.
CovarianceMode parseCovarianceMode(const std::string& name);

class GaussianMap {
 public:
  explicit GaussianMap(const MappingConfig& cfg);

  void insert(const MapSample& s);
  // Drops the least informative entries beyond cfg.max_gaussians; returns how many.
  int enforceLimit();

  size_t size() const { return entries_.size(); }
  const std::vector<MapEntry>& entries() const { return entries_; }
  int64_t fusedSamples() const { return fused_; }
  int64_t droppedEntries() const { return dropped_; }
  CovarianceMode mode() const { return mode_; }

  // The 3DGS primitives (shape rule of the mode, see MappingConfig::covariance_mode).
  Gaussian toGaussian(const MapEntry& e) const;
  std::vector<Gaussian> gaussians() const;
  // The uncertainty of each entry's mean (same order as gaussians()), the prior of the
  // photometric refinement: the fused propagated covariance Lambda^-1 (eq. 13 fused, voxel
  // spread included) in the uncertainty mode, plus (footprint_k footprint)^2 I where
  // cfg.photometric_mean_prior_cov is "footprint"; the sphere that is drawn in the baselines.
  std::vector<Mat3> meanCovariances() const;

 private:
  int64_t voxelKey(const Vec3& p) const;

  MappingConfig cfg_;
  CovarianceMode mode_;
  std::vector<MapEntry> entries_;
  std::unordered_map<int64_t, uint32_t> index_;
  int64_t fused_ = 0;
  int64_t dropped_ = 0;
};

}  // namespace gvio
