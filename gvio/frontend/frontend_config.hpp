#pragma once
// The front-end's one Config struct (DESIGN.md "One Config struct per module"). In-class
// initializers are the defaults; bindFrontendConfig() exposes every field under dotted keys
// ("frontend.detector.cell_px") with a doc string so presets and `--set` can change them.
#include <string>

#include "gvio/core/config.hpp"

namespace gvio {

// FAST corners on a grid of cells (paper eq. 2: new features z_l ~ N(z_l, Sigma_obs)).
struct DetectorConfig {
  int cell_px = 35;              // cell side in pixels
  int max_per_cell = 2;          // at most this many features (tracked + new) per cell
  int fast_threshold = 20;       // initial / nominal FAST intensity threshold per cell
  int fast_threshold_min = 5;    // adaptive lowering stops here
  int fast_threshold_step = 5;   // lowered by this much per retry where a cell yields nothing
  int mask_radius_px = 10;       // no new feature within this radius of an existing one
  int border_px = 8;             // no feature within this distance of the image border
  int max_features = 0;          // global cap on features per frame (0 = none)
  // Tracks drift into each other: after temporal tracking, drop the younger of features
  // closer than mask_radius_px and those beyond max_per_cell + prune_cell_slack in a cell
  // (longest tracks win). The slack avoids churning good tracks that just crossed a cell edge.
  bool prune_tracked = true;
  int prune_cell_slack = 1;
};

// Pyramidal Lucas-Kanade (paper eq. 1) for temporal tracking and for the S-KLT stereo matcher.
struct KltConfig {
  // Square window side. 9 px with at most 10 iterations and a 0.03 px stop, plus the
  // retry_win_px cascade, costs less than half of one 21 px / 30 / 0.01 pass and keeps more
  // tracks on real EuRoC frames (docs/frontend.md, "Speed"). 8 px is ~10% faster on CPUs
  // without AVX-512 (one 8-lane step per row) but tracks worse on flicker and low light.
  // The KLT stereo matcher has its own window (stereo.klt_win_px).
  int win_px = 9;
  int pyr_levels = 3;         // pyramid levels above the base image
  int max_iters = 10;
  double eps = 0.03;          // iteration stops below this update (px)
  // Cascade: points the win_px window loses are tracked again with this wider window (0 or
  // <= win_px: off). The small window is fast and accurate where texture suffices; the
  // wide one rescues low-texture and fast-moving points (docs/frontend.md, "Speed").
  int retry_win_px = 21;
  double fb_max_px = 0.5;     // forward-backward error above which a track is dropped
  double min_eig = 1e-4;      // OpenCV's minimum eigenvalue threshold (textureless windows)
  // LK assumes brightness constancy: scale each image to a fixed mean and standard deviation
  // before building its pyramid, so global gain/offset changes (exposure, left/right
  // difference) do not break the tracks. Off by default: a global statistic also moves when
  // the content changes (occlusions, new scene parts), which biases otherwise good tracks.
  bool normalize_brightness = false;
  // Per-window gain compensation in gvio's kernel (LkParams::gain_compensation): each window
  // matches alpha J to I with alpha = sum I / sum J, so exposure steps, flicker and left/right
  // gain differences neither break nor bias the tracks; local, so content changes elsewhere in
  // the image do not move it. Needs impl = gvio.
  bool gain_compensation = false;
  // Lucas-Kanade kernel: gvio's float/SIMD one (lucas_kanade.hpp, ~2x faster) or OpenCV's
  // calcOpticalFlowPyrLK (the same algorithm in fixed point).
  std::string impl = "gvio";
};

// Classical dense matcher: OpenCV DIS optical flow, left->right plus right->left for the
// left-right consistency error used as the uncertainty proxy.
struct DenseConfig {
  std::string preset = "fast";  // DIS preset: ultrafast | fast | medium
  // Overrides of the preset (-1 keeps the preset's value).
  int finest_scale = -1;        // finest pyramid level DIS computes (0 = full resolution)
  int grad_desc_iters = -1;     // gradient descent iterations per patch
  // Variational refinement iterations (0 = off; -1 = the preset's, 5 for fast/medium). Off
  // for tracking: the smoothed flow is less accurate at corners, where features sit (mean ATE
  // over 11 sequences 0.0037-0.0038 m without it, 0.0043 with it; docs/frontend.md), and
  // the front-end costs ~25% less. The mapper keeps it (mapping.dense_var_refine_iters).
  int var_refine_iters = 0;
  double fb_cap_px = 8.0;         // consistency error clamped here before normalization (eq. 6)
  double norm_eps = 1e-6;         // epsilon of eq. 6
};

struct StereoConfig {
  std::string matcher = "dense";     // klt | dense | searaft
  bool rematch_lost_right = true;    // also match features whose right track was lost
  int max_rematch_tries = 3;         // consecutive failed stereo matches before giving up
  double klt_init_depth_m = 4.0;     // KLT initial guess: the left ray at this depth (0 = same uv)
  // Pyramid levels of the KLT stereo matcher: stereo disparities of near points (50-150 px
  // on EuRoC at 0.3-1 m) exceed the temporal tracker's capture range.
  int klt_pyr_levels = 3;
  // Window side of the KLT stereo matcher (0 = frontend.klt.win_px). Left and right views
  // differ more than consecutive frames (viewpoint, exposure): on the real EuRoC fixture a
  // 21 px window accepts 54% of the new matches, a 9 px one 44% (docs/frontend.md).
  int klt_win_px = 21;
};

struct TemporalConfig {
  std::string tracker = "klt";  // klt | dense | searaft
  bool use_rotation_prior = true;  // predict uv by unproject-rotate-project when a prior is given
};

// Paper eq. 7: uncertainty gate sigma_hat < eps_net, then |z_l^T E z_r| <= eps_geo.
struct VerifierConfig {
  std::string mode = "uncertainty+epipolar";  // none | uncertainty | uncertainty+epipolar
  double eps_net = 0.5;          // reject normalized uncertainty >= eps_net
  double eps_geo = 0.005;        // epipolar threshold (rad when normalized; ~2.3 px at f=458)
  bool normalize_epipolar = true;  // divide |z_l^T E z_r| by |E z_r| (angle to the epipolar plane)
  bool verify_temporal_right = true;  // epipolar-check temporally tracked right observations
  bool depth_check = true;       // triangulate and reject depth outside [min_depth, max_depth]
  double min_depth_m = 0.1;
  double max_depth_m = 100.0;
};

// Paper eq. 2, 3, 8: Sigma_obs for KLT, Sigma_pro = Sigma_obs + lambda sigma_hat^2 I otherwise.
struct CovarianceConfig {
  double sigma_obs_px2 = 1.0;   // isotropic KLT / detection variance (px^2)
  double lambda_px2 = 16.0;     // scale of the uncertainty-informed term (px^2)
  bool weighting = true;        // false: dense/learned observations also get Sigma_obs
};

struct FrontendConfig {
  DetectorConfig detector;
  KltConfig klt;
  DenseConfig dense;
  StereoConfig stereo;
  TemporalConfig temporal;
  VerifierConfig verifier;
  CovarianceConfig covariance;
};

// SEA-RAFT (gvio/learned) as the learned stereo matcher (S-RAFT, frontend.stereo.matcher:
// searaft) and/or temporal tracker (T-RAFT, frontend.temporal.tracker: searaft). Plain data:
// the front-end never includes LibTorch.
struct SearaftConfig {
  std::string weights = "models/searaft_xs_sim.safetensors";  // shipped (docs/learned.md)
  // S (resnet18 encoders) | M (resnet34) | L (M, 12 iterations) | XS (gvio's CPU model) |
  // auto (the file's gvio_model metadata, else S)
  std::string model = "auto";
  int iters = 1;             // refinement iterations (paper: S with 1)
  int scale = 0;             // network input resized by 2^scale (-1: half resolution)
  std::string device = "cpu";
  int threads = 0;           // LibTorch intra-op threads (0 = all cores)
  int feature_cache = 4;     // images whose encoder features are reused across pairs
};
void bindSearaftConfig(ConfigSchema& schema, SearaftConfig* cfg,
                       const std::string& prefix = "searaft");

// Binds every field of *cfg under `prefix` (e.g. "frontend.klt.win_px"). The pointers stay
// valid as long as *cfg lives.
void bindFrontendConfig(ConfigSchema& schema, FrontendConfig* cfg,
                        const std::string& prefix = "frontend");

}  // namespace gvio
