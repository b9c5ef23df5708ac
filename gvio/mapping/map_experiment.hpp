#pragma once
// The paper's mapping claim, measured on a dataset with known poses (ground truth or an
// estimate): build the map from every k-th frame, once per covariance mode (uncertainty-aware,
// isotropic fixed-size, footprint-sized) from the very same triangulated points, and score
// each at held-out frames (not keyframes) -- PSNR/SSIM of the rendering against the real left
// image -- and, where the simulator's true depth exists, the mean distance to the true surface
// and the 95%-ellipsoid coverage. Also renders a given map at given frames (`gvio render`).
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gvio/frontend/frontend_config.hpp"
#include "gvio/mapping/map_evaluation.hpp"
#include "gvio/mapping/mapping_config.hpp"
#include "gvio/mapping/photometric_refine.hpp"

namespace gvio {

struct FrameScore {
  int frame = 0;
  TimeNs t = 0;
  double psnr = 0.0, ssim = 0.0;
  double psnr_covered = 0.0;  // over pixels with accumulated alpha >= 0.5
  double covered = 0.0;       // fraction of such pixels
  double render_ms = 0.0;
};

struct RenderScores {
  std::vector<FrameScore> frames;
  double mean_psnr = 0.0, mean_ssim = 0.0, mean_psnr_covered = 0.0, mean_covered = 0.0;
  double mean_render_ms = 0.0;
};

// Renders `gaussians` at each of `frames` (dataset frame indices) of the dataset with the
// poses of `trajectory` (body in world); scores against the left images. out_dir non-empty:
// writes render_<frame>.png (rendered | real | |difference| side by side). Frames without a
// pose are skipped with a warning in *warnings.
RenderScores renderAndScore(const std::vector<Gaussian>& gaussians, const std::string& dataset,
                            const std::vector<StampedPose>& trajectory,
                            const std::vector<int>& frames, const MappingConfig& cfg,
                            const std::string& out_dir, std::vector<std::string>* warnings);

struct MapExperimentOptions {
  std::string dataset;
  std::string trajectory;  // empty: the dataset's ground truth
  int keyframe_every = 5;
  int max_frames = 0;       // 0: all frames
  int max_eval_frames = 8;  // held-out frames: midpoints between keyframes, evenly subsampled
  // covariance_mode is overridden per mode; photometric_iters > 0: each mode's map is also
  // refined against the keyframe images (photometric_refine.hpp) and scored again, once per
  // entry of refine_params (empty: mapping.photometric_params alone).
  MappingConfig mapping;
  std::vector<std::string> refine_params;
  FrontendConfig frontend;
  std::vector<std::string> modes = {"uncertainty", "isotropic", "footprint"};
  // Isotropic baseline size; <= 0: the median footprint_k * footprint of the samples.
  double isotropic_scale_m = 0.0;
  std::string out_dir;  // non-empty: map_<mode>.ply and render PNGs per mode
  // The true left depth of a frame (CV_32F, gvio/sim/truth.hpp), empty Mat if unknown. The
  // caller supplies the simulator's reader (mapping does not depend on gvio/sim).
  std::function<cv::Mat(TimeNs t)> truth_depth;
};

struct RefinedScore {
  std::string params;  // photometric_params
  RenderScores render;  // after the photometric refinement
  RefineStats refine;
};

struct ModeScore {
  std::string mode;
  size_t gaussians = 0;
  RenderScores render;  // the map as built
  std::vector<RefinedScore> refined;  // one per refine_params entry (photometric_iters > 0)
  SurfaceErrorStats surface;
  CoverageStats coverage;
};

struct MapExperimentResult {
  int keyframes = 0;
  std::vector<int> eval_frames;
  size_t points = 0;  // triangulated samples over all keyframes
  VerifyCounts verify;
  TriangulationCounts triangulation;
  double isotropic_scale_m = 0.0;
  double mean_keyframe_ms = 0.0;  // dense stereo + triangulation per keyframe
  bool has_truth = false;
  std::vector<ModeScore> modes;
  std::vector<std::string> warnings;
};

// Throws std::runtime_error naming the file on unreadable input.
MapExperimentResult runMapExperiment(const MapExperimentOptions& options);

}  // namespace gvio
