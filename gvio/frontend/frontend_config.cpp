#include "gvio/frontend/frontend_config.hpp"

// The configuration keys as a table: one s.add(key, &field, doc, range) per parameter. The
// duplicates tool pairs these lines by shape with the other modules' tables; they are data.
namespace gvio {

namespace {

void bindDetectorKltAndDense(ConfigSchema& s, FrontendConfig* c, const std::string& p) {
  DetectorConfig& d = c->detector;
  s.add(p + "detector.cell_px", &d.cell_px, "grid cell side (px) for FAST detection",
        Range::between(4, 4096));
  s.add(p + "detector.max_per_cell", &d.max_per_cell, "max features (tracked + new) per cell",
        Range::between(1, 10000));
  s.add(p + "detector.fast_threshold", &d.fast_threshold, "nominal FAST threshold per cell",
        Range::between(1, 255));
  s.add(p + "detector.fast_threshold_min", &d.fast_threshold_min,
        "lowest FAST threshold the per-cell adaptation may reach", Range::between(1, 255));
  s.add(p + "detector.fast_threshold_step", &d.fast_threshold_step,
        "threshold decrement per retry where a cell yields no corner", Range::between(1, 255));
  s.add(p + "detector.mask_radius_px", &d.mask_radius_px,
        "no new feature within this radius of an existing one (px)", Range::between(0, 1000));
  s.add(p + "detector.border_px", &d.border_px, "no feature closer than this to the border (px)",
        Range::between(0, 1000));
  s.add(p + "detector.max_features", &d.max_features, "cap on features per frame (0 = none)",
        Range::between(0, 1000000));
  s.add(p + "detector.prune_tracked", &d.prune_tracked,
        "drop tracked features beyond the cell budget or within the mask radius of longer tracks");
  s.add(p + "detector.prune_cell_slack", &d.prune_cell_slack,
        "tracked features may exceed max_per_cell by this much before pruning",
        Range::between(0, 10000));

  KltConfig& k = c->klt;
  s.add(p + "klt.win_px", &k.win_px, "KLT window side (px)", Range::between(3, 101));
  s.add(p + "klt.retry_win_px", &k.retry_win_px,
        "points lost with win_px are tracked again with this wider window (0 = off)",
        Range::between(0, 101));
  s.add(p + "klt.pyr_levels", &k.pyr_levels, "KLT pyramid levels above the base image",
        Range::between(0, 10));
  s.add(p + "klt.max_iters", &k.max_iters, "KLT iterations per level", Range::between(1, 1000));
  s.add(p + "klt.eps", &k.eps, "KLT convergence threshold (px)", Range::above(0, 100));
  s.add(p + "klt.fb_max_px", &k.fb_max_px, "forward-backward error limit (px)",
        Range::above(0, 1000));
  s.add(p + "klt.min_eig", &k.min_eig, "KLT minimum eigenvalue of the window's gradient matrix",
        Range::between(0, 1));
  s.addChoice(p + "klt.impl", &k.impl, {"gvio", "opencv"},
              "Lucas-Kanade kernel: gvio (float; AVX2 or AVX-512 where the CPU has them) or "
              "OpenCV's calcOpticalFlowPyrLK");
  s.add(p + "klt.normalize_brightness", &k.normalize_brightness,
        "scale each image to a fixed mean/std before KLT (global gain/offset invariance)");
  s.add(p + "klt.gain_compensation", &k.gain_compensation,
        "per-window gain compensation in gvio's LK kernel (exposure steps, flicker, left/right "
        "gain)");

  DenseConfig& n = c->dense;
  s.addChoice(p + "dense.preset", &n.preset, {"ultrafast", "fast", "medium"},
              "OpenCV DIS optical flow preset");
  s.add(p + "dense.finest_scale", &n.finest_scale,
        "DIS finest scale (0 = full resolution; -1 = preset)", Range::between(-1, 10));
  s.add(p + "dense.grad_desc_iters", &n.grad_desc_iters,
        "DIS gradient descent iterations (-1 = preset)", Range::between(-1, 1000));
  s.add(p + "dense.var_refine_iters", &n.var_refine_iters,
        "DIS variational refinement iterations (0 = off: sharper flow at the features; -1 = "
        "preset)",
        Range::between(-1, 1000));
  s.add(p + "dense.fb_cap_px", &n.fb_cap_px,
        "left-right consistency error is clamped here before min-max normalization (px)",
        Range::above(0, 10000));
  s.add(p + "dense.norm_eps", &n.norm_eps, "epsilon of the min-max normalization (paper eq. 6)",
        Range::above(0, 1));
}

void bindStereoAndVerification(ConfigSchema& s, FrontendConfig* c, const std::string& p) {
  StereoConfig& st = c->stereo;
  s.addChoice(p + "stereo.matcher", &st.matcher, {"klt", "dense", "searaft"},
              "stereo matcher: klt (S-KLT), dense (DIS flow), searaft (learned)");
  s.add(p + "stereo.rematch_lost_right", &st.rematch_lost_right,
        "also stereo-match features whose right track was lost");
  s.add(p + "stereo.max_rematch_tries", &st.max_rematch_tries,
        "a feature whose stereo match failed this many frames in a row is not retried",
        Range::between(0, 1000000));
  s.add(p + "stereo.klt_pyr_levels", &st.klt_pyr_levels,
        "pyramid levels of the KLT stereo matcher (large disparities need more)",
        Range::between(0, 10));
  s.add(p + "stereo.klt_win_px", &st.klt_win_px,
        "KLT stereo matcher window side (px; 0 = frontend.klt.win_px)", Range::between(0, 101));
  s.add(p + "stereo.klt_init_depth_m", &st.klt_init_depth_m,
        "KLT stereo initial guess: left ray at this depth projected right (0 = same pixel)",
        Range::atLeast(0));

  TemporalConfig& t = c->temporal;
  s.addChoice(p + "temporal.tracker", &t.tracker, {"klt", "dense", "searaft"},
              "temporal tracker on both streams: klt, dense (DIS flow) or searaft (T-RAFT)");
  s.add(p + "temporal.use_rotation_prior", &t.use_rotation_prior,
        "predict tracked positions from the gyro rotation prior when one is given");

  VerifierConfig& v = c->verifier;
  s.addChoice(p + "verifier.mode", &v.mode, {"none", "uncertainty", "uncertainty+epipolar"},
              "stereo verification stages (paper eq. 7)");
  s.add(p + "verifier.eps_net", &v.eps_net, "reject normalized uncertainty >= eps_net",
        Range::above(0, 1));
  s.add(p + "verifier.eps_geo", &v.eps_geo,
        "epipolar threshold on |z_l^T E z_r| (divided by |E z_r| when normalized: radians)",
        Range::above(0, 3.2));
  s.add(p + "verifier.normalize_epipolar", &v.normalize_epipolar,
        "divide the epipolar residual by |E z_r| (angle to the epipolar plane)");
  s.add(p + "verifier.verify_temporal_right", &v.verify_temporal_right,
        "also epipolar-check temporally tracked right observations every frame");
  s.add(p + "verifier.depth_check", &v.depth_check, "reject triangulated depth out of range");
  s.add(p + "verifier.min_depth_m", &v.min_depth_m, "depth range check: minimum (m)",
        Range::atLeast(0));
  s.add(p + "verifier.max_depth_m", &v.max_depth_m, "depth range check: maximum (m)",
        Range::above(0));

  CovarianceConfig& cv = c->covariance;
  s.add(p + "covariance.sigma_obs_px2", &cv.sigma_obs_px2,
        "Sigma_obs: isotropic variance of KLT/detected observations (px^2)", Range::above(0));
  s.add(p + "covariance.lambda_px2", &cv.lambda_px2,
        "lambda of Sigma_pro = Sigma_obs + lambda sigma_hat^2 I (px^2, paper eq. 8)",
        Range::atLeast(0));
  s.add(p + "covariance.weighting", &cv.weighting,
        "uncertainty-informed covariance for dense/learned matches (off: Sigma_obs)");
}

}  // namespace

void bindFrontendConfig(ConfigSchema& s, FrontendConfig* c, const std::string& prefix) {
  const std::string p = prefix.empty() ? "" : prefix + ".";
  bindDetectorKltAndDense(s, c, p);
  bindStereoAndVerification(s, c, p);
}

void bindSearaftConfig(ConfigSchema& s, SearaftConfig* c, const std::string& prefix) {
  const std::string p = prefix.empty() ? "" : prefix + ".";
  s.add(p + "weights", &c->weights,
        "SEA-RAFT checkpoint (.safetensors, official names; see docs/learned.md)");
  s.addChoice(p + "model", &c->model, {"auto", "S", "M", "L", "XS"},
              "SEA-RAFT architecture: auto (from the file, else S), S (resnet18 depth), M "
              "(resnet34), L (M with 12 iterations), XS (gvio's CPU model)");
  s.add(p + "iters", &c->iters, "SEA-RAFT refinement iterations (1, 2, 4, 12)",
        Range::between(1, 100));
  s.add(p + "scale", &c->scale, "SEA-RAFT input resized by 2^scale (0 full, -1 half resolution)",
        Range::between(-4, 0));
  s.addChoice(p + "device", &c->device, {"cpu", "cuda"}, "where SEA-RAFT runs");
  s.add(p + "threads", &c->threads, "LibTorch intra-op threads for SEA-RAFT (0 = all cores)",
        Range::between(0, 1024));
  s.add(p + "feature_cache", &c->feature_cache,
        "images whose SEA-RAFT features are kept for reuse across pairs (0 = off)",
        Range::between(0, 1000));
}

}  // namespace gvio
