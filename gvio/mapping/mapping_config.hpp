#pragma once
// The mapping module's one Config struct (DESIGN.md "One Config struct per module"): dense
// stereo per keyframe, triangulation with covariance (paper eq. 12-13), Gaussian primitives,
// voxel-hash fusion, rendering. bindMappingConfig() exposes every field under "mapping.*".
#include <string>

#include "gvio/core/config.hpp"

namespace gvio {

struct MappingConfig {
  bool enabled = false;  // the pipeline builds a map (and writes map.ply) only when true

  // Dense stereo per keyframe: the dense matcher sampled on a regular grid of left pixels.
  std::string matcher = "dense";  // dense | searaft (the front-end's verifier gates both)
  // DIS finest pyramid level for the keyframe flow (-1: the front-end's). Keyframes are few, so
  // mapping affords half resolution (1) where tracking uses the preset's quarter (2): the
  // median relative depth error on the simulated room drops from 1.4% to 0.8% (docs/mapping.md).
  int dense_finest_scale = 1;
  // DIS variational refinement of the keyframe flow (-1: the front-end's, which turns it off
  // for tracking). The map samples the flow densely, where the smoothing helps: the preset's 5.
  int dense_var_refine_iters = 5;
  int stride_px = 4;         // grid step of the sampled left pixels
  int border_px = 4;         // no samples closer than this to the image border
  double min_depth_m = 0.2;  // depth range of kept points (left camera z)
  double max_depth_m = 12.0;

  // Eq. 12 noise: Sigma_obs (left) and Sigma_pro = Sigma_obs + lambda sigma_hat^2 I (right).
  // Negative: take the front-end's covariance.sigma_obs_px2 / lambda_px2.
  double sigma_obs_px2 = -1.0;
  double lambda_px2 = -1.0;
  int refine_iters = 2;  // Gauss-Newton steps after DLT (so that H^-1 is the estimate's covariance)
  // Ill-conditioned points (tiny parallax, huge covariance) are dropped.
  double max_sigma_m = 2.0;     // largest standard deviation (sqrt of max eigenvalue)
  double max_rel_sigma = 0.3;   // largest sigma / depth
  double max_condition = 1e10;  // largest condition number of H

  // Gaussian primitives.
  // uncertainty: covariance of eq. 13 (+ footprint), information-weighted fusion;
  // isotropic: fixed-size spheres (fixed_scale_m), equally weighted fusion (the baseline);
  // footprint: spheres sized by the pixel footprint only, equally weighted fusion.
  std::string covariance_mode = "uncertainty";
  double fixed_scale_m = 0.01;  // isotropic mode: the scale of every Gaussian
  // Added to the propagated covariance: (footprint_k * stride * z / f)^2 I, the surface patch
  // that one grid sample stands for (0 = the propagated covariance alone).
  double footprint_k = 0.5;
  double min_scale_m = 0.001;  // scales (sqrt of eigenvalues) are clamped to this range
  double max_scale_m = 0.05;   // limits the depth-direction needles (docs/mapping.md)
  double opacity_max = 0.95;   // opacity = opacity_max * (1 - mean sigma_hat), clamped
  double opacity_min = 0.3;

  // Fusion in a voxel hash.
  double voxel_m = 0.02;
  int max_gaussians = 1000000;  // beyond this the least informative are dropped first

  // Renderer (EWA splatting).
  int tile_px = 16;
  double dilation_px2 = 0.3;       // low-pass filter added to every 2D covariance (3DGS)
  double min_alpha = 1.0 / 255.0;  // splat contributions below this are skipped
  double background = 0.0;         // intensity in [0,1] where nothing is rendered
  int render_threads = 1;
  double render_near_m = 0.2;           // Gaussians nearer than this (camera z) are not drawn
  double render_frustum_margin = 0.15;  // ... nor those projecting beyond this image fraction

  // Optional photometric refinement (photometric_refine.hpp) of the Gaussians against the
  // keyframe images: Adam steps, one keyframe image per step in turn. In `gvio run` it runs once,
  // at the end, on the kept keyframe images with their estimated poses, before map.ply is written.
  int photometric_iters = 0;             // 0: off
  // appearance: intensities and opacities; means: also the means, under the Mahalanobis prior of
  // their propagated covariance; all: also the scales and rotations.
  std::string photometric_params = "appearance";
  double photometric_lr_colour = 0.02;   // Adam step on the gray intensity in [0,1]
  double photometric_lr_opacity = 0.05;  // Adam step on logit(opacity)
  // How the means are stepped. metric: Adam on the mean itself, lr_mean in metres; whitened:
  // Adam on z = L^-1 (mean - mean_0), Sigma_0 = L L^T the propagated covariance, lr_mean in
  // standard deviations (uncertain directions move more). Both under the prior and gate below.
  // Measured (docs/mapping.md): whitened steps random-walk the weakly observed means along their
  // rays (7 cm mean shift, -1.1 dB PSNRcov); metric 1 mm steps gain on every score.
  std::string photometric_mean_space = "metric";
  double photometric_lr_mean = 0.001;
  double photometric_lr_scale = 0.005;     // Adam step on log(scale)
  double photometric_lr_rotation = 0.002;  // Adam step on the rotation increment (rad)
  // Prior: per step, loss = MSE + lambda / N_px * sum |z|^2 -- the negative log posterior with a
  // photometric noise sigma_I^2 = lambda (intensities in [0,1]), scaled by 2 sigma_I^2 / N_px.
  double photometric_mean_prior = 0.01;
  // The prior's covariance in the uncertainty mode: propagated (Lambda^-1 of the fused entry) or
  // footprint (+ (footprint_k footprint)^2 I: a Gaussian stands for a surface patch, so it may
  // slide across the ray within that patch, not only within the point's sub-mm lateral sigma).
  // Measured (docs/mapping.md): propagated alone holds the means too tightly across the ray
  // (-0.15 dB PSNR covered against no prior); footprint matches no prior's held-out scores while
  // moving the means half as far.
  std::string photometric_mean_prior_cov = "footprint";
  // Hard bound |z|^2 <= gate (chi2_3 95% = 7.815: the mean stays inside its 95% ellipsoid).
  double photometric_mean_gate = 7.815;  // 0: no bound
  int photometric_keyframes = 20;          // gvio run: keyframe images kept (evenly thinned)
  double photometric_image_scale = 1.0;    // gvio run: kept images resized by this, (0, 1]
};

// Throws std::invalid_argument naming the mapping.* key of the first out-of-range value.
void validateMappingConfig(const MappingConfig& cfg);

// Binds every field under `prefix` (default "mapping"). The pointers stay valid while *cfg lives.
void bindMappingConfig(ConfigSchema& schema, MappingConfig* cfg,
                       const std::string& prefix = "mapping");

}  // namespace gvio
