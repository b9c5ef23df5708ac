#pragma once
// Keyframe mapper: dense stereo on a pixel grid (the front-end's dense matcher, gated by the
// front-end's verifier: uncertainty, epipolar, depth range), DLT triangulation with the
// covariance of eq. 12-13 in the world frame of the keyframe pose, and fusion into the
// voxel-hash GaussianMap. The pipeline calls addKeyframe() with each keyframe's estimate.
#include <memory>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/core/timer.hpp"
#include "gvio/frontend/frontend_config.hpp"
#include "gvio/frontend/stereo_matcher.hpp"
#include "gvio/frontend/stereo_verifier.hpp"
#include "gvio/io/dataset.hpp"
#include "gvio/mapping/gaussian_map.hpp"
#include "gvio/mapping/mapping_config.hpp"
#include "gvio/mapping/triangulation.hpp"

namespace gvio {

// Dense stereo of one keyframe: the verified grid samples.
struct DenseStereoSamples {
  std::vector<Vec2> uv_l, uv_r;
  std::vector<double> sigma_hat;  // normalized matcher uncertainty (0 when it has none)
  VerifyCounts verify;
};

class KeyframeStereo {
 public:
  KeyframeStereo(const MappingConfig& cfg, const FrontendConfig& fe, const StereoCalibration& calib,
                 const LearnedMatcherFactory& learned = {});
  DenseStereoSamples match(const cv::Mat& left, const cv::Mat& right);
  const StereoMatcher& matcher() const { return *matcher_; }

 private:
  MappingConfig cfg_;
  std::unique_ptr<StereoMatcher> matcher_;
  std::unique_ptr<StereoVerifier> verifier_;
  std::vector<Vec2> grid_;
  cv::Size grid_size_;
};

// The triangulated points of one keyframe before fusion (kept for evaluation).
struct KeyframePoints {
  int frame_index = 0;
  TimeNs t = 0;
  SE3 T_w_c0;
  std::vector<Vec2> uv_l;
  std::vector<StereoPoint> points;  // left camera frame: p, H (eq. 12), H^-1
  std::vector<MapSample> samples;   // world frame (eq. 13), same order
  VerifyCounts verify;
  TriangulationCounts triangulation;
};

struct MappingStats {
  int keyframes = 0;
  VerifyCounts verify;
  TriangulationCounts triangulation;
};

class GaussianMapper {
 public:
  // fe supplies the verifier thresholds (eps_net, eps_geo), the dense matcher settings and,
  // unless mapping overrides them, Sigma_obs and lambda. learned builds SEA-RAFT when
  // cfg.matcher == "searaft". Throws std::invalid_argument on a bad configuration.
  GaussianMapper(const MappingConfig& cfg, const FrontendConfig& fe, const StereoCalibration& calib,
                 const LearnedMatcherFactory& learned = {});

  // Dense stereo + triangulation + fusion of one keyframe (T_w_b: body in world).
  void addKeyframe(const StereoFrame& frame, const SE3& T_w_b);
  // The first two steps alone (no fusion): what addKeyframe fuses.
  KeyframePoints triangulateKeyframe(const StereoFrame& frame, const SE3& T_w_b);
  // Drops the least informative entries beyond cfg.max_gaussians.
  static void fuseInto(const KeyframePoints& kf, GaussianMap* map);

  const GaussianMap& map() const { return map_; }
  const MappingStats& stats() const { return stats_; }
  const TimerRegistry& timers() const { return timers_; }
  const MappingConfig& config() const { return cfg_; }
  // map().gaussians() in the 3DGS PLY layout (gaussian_ply.hpp).
  void writePly(const std::string& path) const;

  double sigmaObsPx2() const { return sigma_obs_px2_; }
  double lambdaPx2() const { return lambda_px2_; }

 private:
  MappingConfig cfg_;
  StereoCalibration calib_;
  KeyframeStereo stereo_;
  GaussianMap map_;
  TriangulationLimits limits_;
  double sigma_obs_px2_ = 1.0;
  double lambda_px2_ = 0.0;
  MappingStats stats_;
  TimerRegistry timers_;
};

}  // namespace gvio
