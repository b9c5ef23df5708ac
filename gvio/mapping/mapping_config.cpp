#include "gvio/mapping/mapping_config.hpp"

#include <stdexcept>

// The configuration keys as a table: one s.add(key, &field, doc, range) per parameter. The
// duplicates tool pairs these lines by shape with the other modules' tables; they are data.
namespace gvio {

namespace {

void bindGaussianInitAndRender(ConfigSchema& s, MappingConfig* c, const std::string& p) {
  s.add(p + "enabled", &c->enabled, "build the uncertainty-aware Gaussian map (map.ply)");
  s.addChoice(p + "matcher", &c->matcher, {"dense", "searaft"},
              "dense stereo matcher per keyframe (gated by the front-end's verifier)");
  s.add(p + "dense_finest_scale", &c->dense_finest_scale,
        "DIS finest pyramid level of the keyframe flow (-1 = frontend.dense.finest_scale)",
        Range::between(-1, 10));
  s.add(p + "dense_var_refine_iters", &c->dense_var_refine_iters,
        "DIS variational refinement iterations of the keyframe flow (-1 = "
        "frontend.dense.var_refine_iters)",
        Range::between(-1, 1000));
  s.add(p + "stride_px", &c->stride_px, "grid step of the sampled left pixels (px)",
        Range::between(1, 10000));
  s.add(p + "border_px", &c->border_px, "no samples closer than this to the border (px)",
        Range::between(0, 10000));
  s.add(p + "min_depth_m", &c->min_depth_m, "nearest kept point (left camera z, m)",
        Range::above(0));
  s.add(p + "max_depth_m", &c->max_depth_m, "farthest kept point (left camera z, m)",
        Range::above(0));
  s.add(p + "sigma_obs_px2", &c->sigma_obs_px2,
        "Sigma_obs of eq. 12 (px^2); negative = frontend.covariance.sigma_obs_px2", Range::any());
  s.add(p + "lambda_px2", &c->lambda_px2,
        "lambda of Sigma_pro = Sigma_obs + lambda sigma_hat^2 I (px^2); negative = front-end's",
        Range::any());
  s.add(p + "refine_iters", &c->refine_iters, "Gauss-Newton steps after the DLT triangulation",
        Range::between(0, 100));
  s.add(p + "max_sigma_m", &c->max_sigma_m, "drop points whose largest std deviation exceeds this",
        Range::above(0));
  s.add(p + "max_rel_sigma", &c->max_rel_sigma,
        "drop points whose largest sigma / depth exceeds this", Range::above(0));
  s.add(p + "max_condition", &c->max_condition, "drop points whose H condition number exceeds this",
        Range::atLeast(1));
  s.addChoice(p + "covariance_mode", &c->covariance_mode, {"uncertainty", "isotropic", "footprint"},
              "Gaussian shape: propagated covariance, fixed spheres, or footprint spheres");
  s.add(p + "fixed_scale_m", &c->fixed_scale_m, "isotropic mode: scale of every Gaussian (m)",
        Range::above(0));
  s.add(p + "footprint_k", &c->footprint_k,
        "adds (k * stride * z / f)^2 I to the covariance (the sample's surface patch)",
        Range::atLeast(0));
  s.add(p + "min_scale_m", &c->min_scale_m, "smallest Gaussian scale (m)", Range::above(0));
  s.add(p + "max_scale_m", &c->max_scale_m, "largest Gaussian scale (m)", Range::above(0));
  s.add(p + "opacity_max", &c->opacity_max, "opacity of a fully confident Gaussian",
        Range::between(0, 1));
  s.add(p + "opacity_min", &c->opacity_min, "lowest opacity", Range::between(0, 1));
  s.add(p + "voxel_m", &c->voxel_m, "voxel size of the fusion hash (m)", Range::above(0));
  s.add(p + "max_gaussians", &c->max_gaussians, "map size cap (least informative dropped first)",
        Range::atLeast(1));
  s.add(p + "tile_px", &c->tile_px, "renderer tile side (px)", Range::between(1, 1024));
  s.add(p + "dilation_px2", &c->dilation_px2, "low-pass variance added to each 2D covariance",
        Range::atLeast(0));
  s.add(p + "min_alpha", &c->min_alpha, "splat contributions below this alpha are skipped",
        Range::between(0, 1));
  s.add(p + "background", &c->background, "rendered intensity where the map is empty [0,1]",
        Range::between(0, 1));
  s.add(p + "render_near_m", &c->render_near_m, "renderer near plane (camera z, m)",
        Range::above(0));
  s.add(p + "render_frustum_margin", &c->render_frustum_margin,
        "Gaussians whose centre projects beyond the image enlarged by this fraction are culled",
        Range::atLeast(0));
  s.add(p + "render_threads", &c->render_threads, "renderer threads (tiles are independent)",
        Range::between(0, 1024));
}

void bindPhotometricRefinement(ConfigSchema& s, MappingConfig* c, const std::string& p) {
  s.add(p + "photometric_iters", &c->photometric_iters,
        "photometric refinement against the keyframe images: Adam steps, one keyframe each "
        "(0 = off; gvio run: once, at the end)",
        Range::atLeast(0));
  s.addChoice(p + "photometric_params", &c->photometric_params, {"appearance", "means", "all"},
              "photometric refinement fits: appearance (intensities, opacities), means (+ means "
              "under their covariance prior), all (+ scales, rotations)");
  s.add(p + "photometric_lr_colour", &c->photometric_lr_colour,
        "photometric refinement: Adam step size of the intensities", Range::above(0));
  s.add(p + "photometric_lr_opacity", &c->photometric_lr_opacity,
        "photometric refinement: Adam step size of the opacity logits", Range::above(0));
  s.addChoice(p + "photometric_mean_space", &c->photometric_mean_space, {"metric", "whitened"},
              "photometric refinement: means stepped in metres, or as offsets whitened by their "
              "propagated covariance");
  s.add(p + "photometric_lr_mean", &c->photometric_lr_mean,
        "photometric refinement: Adam step of the means (metric: m; whitened: standard deviations)",
        Range::above(0));
  s.add(p + "photometric_lr_scale", &c->photometric_lr_scale,
        "photometric refinement: Adam step size of the log scales", Range::above(0));
  s.add(p + "photometric_lr_rotation", &c->photometric_lr_rotation,
        "photometric refinement: Adam step size of the rotation increments (rad)", Range::above(0));
  s.add(p + "photometric_mean_prior", &c->photometric_mean_prior,
        "photometric refinement: weight lambda of the Mahalanobis prior on the means (sigma_I^2)",
        Range::atLeast(0));
  s.addChoice(p + "photometric_mean_prior_cov", &c->photometric_mean_prior_cov,
              {"propagated", "footprint"},
              "photometric refinement: the means' prior covariance (uncertainty mode): the "
              "propagated one, or + the footprint patch");
  s.add(p + "photometric_mean_gate", &c->photometric_mean_gate,
        "photometric refinement: largest Mahalanobis d^2 of a mean from its start (0 = none)",
        Range::atLeast(0));
  s.add(p + "photometric_keyframes", &c->photometric_keyframes,
        "gvio run: keyframe images kept for the refinement (evenly thinned beyond)",
        Range::between(1, 100000));
  s.add(p + "photometric_image_scale", &c->photometric_image_scale,
        "gvio run: the kept keyframe images are resized by this factor, (0, 1]",
        Range::above(0, 1));
}

}  // namespace

void bindMappingConfig(ConfigSchema& s, MappingConfig* c, const std::string& prefix) {
  const std::string p = prefix.empty() ? "" : prefix + ".";
  bindGaussianInitAndRender(s, c, p);
  bindPhotometricRefinement(s, c, p);
}

namespace {
void require(bool ok, const std::string& key, const std::string& what, double value) {
  if (ok) return;
  std::string v = std::to_string(value);
  if (v.find('.') != std::string::npos) {
    v.erase(v.find_last_not_of('0') + 1);
    if (v.back() == '.') v.pop_back();
  }
  throw std::invalid_argument("mapping." + key + " must be " + what + ", got " + v);
}
}  // namespace

void validateMappingConfig(const MappingConfig& c) {
  require(c.stride_px >= 1, "stride_px", ">= 1", c.stride_px);
  require(c.voxel_m > 0.0, "voxel_m", "> 0", c.voxel_m);
  require(c.photometric_iters >= 0, "photometric_iters", ">= 0", c.photometric_iters);
  if (c.photometric_params != "appearance" && c.photometric_params != "means" &&
      c.photometric_params != "all")
    throw std::invalid_argument(
        "mapping.photometric_params: expected appearance, means or all, got '" +
        c.photometric_params + "'");
  if (c.photometric_mean_space != "whitened" && c.photometric_mean_space != "metric")
    throw std::invalid_argument(
        "mapping.photometric_mean_space: expected whitened or metric, got '" +
        c.photometric_mean_space + "'");
  if (c.photometric_mean_prior_cov != "propagated" && c.photometric_mean_prior_cov != "footprint")
    throw std::invalid_argument(
        "mapping.photometric_mean_prior_cov: expected propagated or footprint, got '" +
        c.photometric_mean_prior_cov + "'");
  require(c.photometric_lr_colour > 0.0, "photometric_lr_colour", "> 0", c.photometric_lr_colour);
  require(c.photometric_lr_opacity > 0.0, "photometric_lr_opacity", "> 0",
          c.photometric_lr_opacity);
  require(c.photometric_lr_mean > 0.0, "photometric_lr_mean", "> 0", c.photometric_lr_mean);
  require(c.photometric_lr_scale > 0.0, "photometric_lr_scale", "> 0", c.photometric_lr_scale);
  require(c.photometric_lr_rotation > 0.0, "photometric_lr_rotation", "> 0",
          c.photometric_lr_rotation);
  require(c.photometric_mean_prior >= 0.0, "photometric_mean_prior", ">= 0",
          c.photometric_mean_prior);
  require(c.photometric_mean_gate >= 0.0, "photometric_mean_gate", ">= 0 (0 = no bound)",
          c.photometric_mean_gate);
  require(c.photometric_keyframes >= 1, "photometric_keyframes", ">= 1", c.photometric_keyframes);
  require(c.photometric_image_scale > 0.0 && c.photometric_image_scale <= 1.0,
          "photometric_image_scale", "in (0, 1]", c.photometric_image_scale);
}

}  // namespace gvio
