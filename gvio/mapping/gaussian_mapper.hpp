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
#include "gvio/mapping/photometric_refine.hpp"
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

// What GaussianMapper::refine() did: the photometric refinement against the kept keyframes.
struct MapRefinement {
  bool done = false;
  int keyframes_kept = 0;     // images refined against (at most cfg.photometric_keyframes)
  int keyframes_seen = 0;     // keyframes mapped
  int image_width = 0, image_height = 0;  // of the kept images (photometric_image_scale)
  RefineStats stats;
  // Mean PSNR of the kept keyframes (their own images, at the kept resolution) before and after.
  double psnr_before_db = 0.0, psnr_after_db = 0.0;
  double total_ms = 0.0;  // PSNR renders included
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

  // With cfg.photometric_iters > 0 the mapper keeps the left images of at most
  // cfg.photometric_keyframes keyframes (resized by photometric_image_scale) and their poses:
  // when full, every second kept image is dropped and from then on only every 2^k-th keyframe is
  // kept, so the kept set stays evenly spread over the run. refine() fits the map to them
  // (photometric_refine.hpp) and scores them before and after; the refined Gaussians replace
  // map().gaussians() in gaussians() and writePly(). Keyframes added later are fused into the map
  // as usual but the refined values are dropped (refine() is meant for the end of a run).
  const MapRefinement& refine();
  const MapRefinement& refinement() const { return refinement_; }
  size_t keptKeyframes() const { return kept_.size(); }
  // The final primitives: the refined ones after refine(), else map().gaussians().
  std::vector<Gaussian> gaussians() const;

  const GaussianMap& map() const { return map_; }
  const MappingStats& stats() const { return stats_; }
  const TimerRegistry& timers() const { return timers_; }
  const MappingConfig& config() const { return cfg_; }
  // gaussians() in the 3DGS PLY layout (gaussian_ply.hpp).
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
  // Kept keyframe images for refine().
  struct KeptImage {
    int index;
    SE3 T_w_c0;
    cv::Mat image;  // CV_8UC1, refine_cam_'s size
  };
  void keepImage(const StereoFrame& frame, const SE3& T_w_c0);
  std::vector<KeptImage> kept_;
  int keep_every_ = 1;
  int keyframes_seen_ = 0;
  std::unique_ptr<CameraModel> refine_cam_;  // camera 0 at the kept resolution
  std::vector<Gaussian> refined_;
  MapRefinement refinement_;
};

}  // namespace gvio
