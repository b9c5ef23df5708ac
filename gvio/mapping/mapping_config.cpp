#include "gvio/mapping/mapping_config.hpp"

namespace gvio {

void bindMappingConfig(ConfigSchema& s, MappingConfig* c, const std::string& prefix) {
  const std::string p = prefix.empty() ? "" : prefix + ".";
  s.add(p + "enabled", &c->enabled, "build the uncertainty-aware Gaussian map (map.ply)");
  s.addChoice(p + "matcher", &c->matcher, {"dense", "searaft"},
              "dense stereo matcher per keyframe (gated by the front-end's verifier)");
  s.add(p + "dense_finest_scale", &c->dense_finest_scale,
        "DIS finest pyramid level of the keyframe flow (-1 = frontend.dense.finest_scale)");
  s.add(p + "stride_px", &c->stride_px, "grid step of the sampled left pixels (px)");
  s.add(p + "border_px", &c->border_px, "no samples closer than this to the border (px)");
  s.add(p + "min_depth_m", &c->min_depth_m, "nearest kept point (left camera z, m)");
  s.add(p + "max_depth_m", &c->max_depth_m, "farthest kept point (left camera z, m)");
  s.add(p + "sigma_obs_px2", &c->sigma_obs_px2,
        "Sigma_obs of eq. 12 (px^2); negative = frontend.covariance.sigma_obs_px2");
  s.add(p + "lambda_px2", &c->lambda_px2,
        "lambda of Sigma_pro = Sigma_obs + lambda sigma_hat^2 I (px^2); negative = front-end's");
  s.add(p + "refine_iters", &c->refine_iters, "Gauss-Newton steps after the DLT triangulation");
  s.add(p + "max_sigma_m", &c->max_sigma_m, "drop points whose largest std deviation exceeds this");
  s.add(p + "max_rel_sigma", &c->max_rel_sigma,
        "drop points whose largest sigma / depth exceeds this");
  s.add(p + "max_condition", &c->max_condition,
        "drop points whose H condition number exceeds this");
  s.addChoice(p + "covariance_mode", &c->covariance_mode, {"uncertainty", "isotropic", "footprint"},
              "Gaussian shape: propagated covariance, fixed spheres, or footprint spheres");
  s.add(p + "fixed_scale_m", &c->fixed_scale_m, "isotropic mode: scale of every Gaussian (m)");
  s.add(p + "footprint_k", &c->footprint_k,
        "adds (k * stride * z / f)^2 I to the covariance (the sample's surface patch)");
  s.add(p + "min_scale_m", &c->min_scale_m, "smallest Gaussian scale (m)");
  s.add(p + "max_scale_m", &c->max_scale_m, "largest Gaussian scale (m)");
  s.add(p + "opacity_max", &c->opacity_max, "opacity of a fully confident Gaussian");
  s.add(p + "opacity_min", &c->opacity_min, "lowest opacity");
  s.add(p + "voxel_m", &c->voxel_m, "voxel size of the fusion hash (m)");
  s.add(p + "max_gaussians", &c->max_gaussians, "map size cap (least informative dropped first)");
  s.add(p + "tile_px", &c->tile_px, "renderer tile side (px)");
  s.add(p + "dilation_px2", &c->dilation_px2, "low-pass variance added to each 2D covariance");
  s.add(p + "min_alpha", &c->min_alpha, "splat contributions below this alpha are skipped");
  s.add(p + "background", &c->background, "rendered intensity where the map is empty [0,1]");
  s.add(p + "render_near_m", &c->render_near_m, "renderer near plane (camera z, m)");
  s.add(p + "render_frustum_margin", &c->render_frustum_margin,
        "Gaussians whose centre projects beyond the image enlarged by this fraction are culled");
  s.add(p + "render_threads", &c->render_threads, "renderer threads (tiles are independent)");
  s.add(p + "photometric_iters", &c->photometric_iters,
        "photometric refinement of colours/opacities: Adam steps, one keyframe each (0 = off)");
  s.add(p + "photometric_lr_colour", &c->photometric_lr_colour,
        "photometric refinement: Adam step size of the intensities");
  s.add(p + "photometric_lr_opacity", &c->photometric_lr_opacity,
        "photometric refinement: Adam step size of the opacity logits");
}

}  // namespace gvio
