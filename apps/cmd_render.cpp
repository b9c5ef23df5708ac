// gvio render --map map.ply --dataset DIR --trajectory FILE [--frames LIST] --out DIR
//   Renders a 3DGS-layout map (EWA splatting, gvio/mapping/splat_renderer.hpp) at the left
//   camera of the given dataset frames, with the trajectory's body poses, and scores it
//   against the real left images: render_scores.json, render_<frame>.png (rendered | real |
//   |difference|).
// gvio render --compare --dataset DIR [--trajectory FILE] --out DIR [--keyframe-every K]
//             [--eval-frames N] [--max-frames N] [--isotropic-scale M] [--set key=value ...]
//   The mapping comparison (gvio/mapping/map_experiment.hpp): maps from every K-th frame,
//   uncertainty-aware vs isotropic fixed-size vs footprint-sized Gaussians from the same
//   points, scored at held-out frames; with the simulator's truth (gvio sim --truth) also the
//   surface error and the 95%-ellipsoid coverage. Writes comparison.json and <mode>/map.ply.
//   --refine N (mapping.photometric_iters): each map is also refined photometrically against
//   the keyframe images and scored again (<mode>/refined/; with --refine-params a,b once per
//   parameter set, <mode>/refined_<a>/). --modes picks the modes.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/commands.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/text_util.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/mapping/gaussian_ply.hpp"
#include "gvio/mapping/map_experiment.hpp"
#include "gvio/sim/truth.hpp"

namespace gvio::cli {
namespace {

namespace fs = std::filesystem;

struct RenderRequest {
  std::string map, dataset, trajectory, frames, out;
  std::vector<std::string> sets;
  bool compare = false;
  int keyframe_every = 5, eval_frames = 8, max_frames = 0, refine = -1;
  std::string modes, refine_params;
  double isotropic_scale = 0.0;
};

// "3,10,20-30" -> {3, 10, 20..30}; empty -> every 10th frame.
std::vector<int> parseFrames(const std::string& list, int n) {
  std::vector<int> out;
  if (text::trim(list).empty()) {
    for (int i = 0; i < n; i += 10) out.push_back(i);
    return out;
  }
  for (const std::string& item : text::split(list, ',')) {
    const std::string s = text::trim(item);
    const size_t dash = s.find('-', 1);
    try {
      size_t used = 0;
      if (dash == std::string::npos) {
        out.push_back(std::stoi(s, &used));
        if (used != s.size()) throw std::invalid_argument(s);
      } else {
        const int a = std::stoi(s.substr(0, dash)), b = std::stoi(s.substr(dash + 1));
        for (int i = a; i <= b; ++i) out.push_back(i);
      }
    } catch (const std::exception&) {
      throw std::runtime_error("--frames: '" + s + "' is not a frame index or range a-b");
    }
  }
  for (int f : out)
    if (f < 0 || f >= n)
      throw std::runtime_error("--frames: frame " + std::to_string(f) + " outside 0.." +
                               std::to_string(n - 1));
  return out;
}

nlohmann::json scoresJson(const RenderScores& s) {
  nlohmann::json j;
  j["mean_psnr_db"] = s.mean_psnr;
  j["mean_ssim"] = s.mean_ssim;
  j["mean_psnr_covered_db"] = s.mean_psnr_covered;
  j["mean_covered"] = s.mean_covered;
  j["mean_render_ms"] = s.mean_render_ms;
  for (const FrameScore& f : s.frames)
    j["frames"].push_back({{"frame", f.frame},
                           {"t_ns", f.t},
                           {"psnr_db", f.psnr},
                           {"ssim", f.ssim},
                           {"psnr_covered_db", f.psnr_covered},
                           {"covered", f.covered},
                           {"render_ms", f.render_ms}});
  return j;
}

void writeJson(const fs::path& p, const nlohmann::json& j) {
  writeFileAtomic(p.string(), j.dump(2) + "\n");
}

ConfigSchema bindConfigs(MappingConfig* m, FrontendConfig* fe,
                         const std::vector<std::string>& sets) {
  ConfigSchema schema;
  bindMappingConfig(schema, m);
  bindFrontendConfig(schema, fe);
  for (const std::string& s : sets) schema.applyOverride(s);
  return schema;
}

int runRender(const RenderRequest& q) {
  MappingConfig mcfg;
  FrontendConfig fe;
  bindConfigs(&mcfg, &fe, q.sets);
  if (q.map.empty()) throw std::runtime_error("render: --map is required (or use --compare)");
  if (q.trajectory.empty()) throw std::runtime_error("render: --trajectory is required");
  const std::vector<Gaussian> gs = readGaussianPly(q.map);
  const EurocReader probe(q.dataset);
  const std::vector<int> frames = parseFrames(q.frames, static_cast<int>(probe.numFrames()));
  std::vector<std::string> warnings;
  fs::create_directories(q.out);
  const RenderScores s =
      renderAndScore(gs, q.dataset, readTrajectory(q.trajectory), frames, mcfg, q.out, &warnings);
  for (const std::string& w : warnings)
    std::fprintf(stderr, "gvio render: warning: %s\n", w.c_str());
  nlohmann::json j = scoresJson(s);
  j["map"] = q.map;
  j["gaussians"] = gs.size();
  writeJson(fs::path(q.out) / "render_scores.json", j);
  std::printf(
      "gvio render: %zu Gaussians, %zu frames: PSNR %.2f dB, SSIM %.4f, covered %.3f, "
      "%.1f ms/frame\n",
      gs.size(), s.frames.size(), s.mean_psnr, s.mean_ssim, s.mean_covered, s.mean_render_ms);
  return s.frames.empty() ? 1 : 0;
}

int runCompare(const RenderRequest& q) {
  MapExperimentOptions o;
  const ConfigSchema schema = bindConfigs(&o.mapping, &o.frontend, q.sets);
  o.dataset = q.dataset;
  o.trajectory = q.trajectory;
  o.keyframe_every = q.keyframe_every;
  o.max_eval_frames = q.eval_frames;
  o.max_frames = q.max_frames;
  o.isotropic_scale_m = q.isotropic_scale;
  o.out_dir = q.out;
  if (q.refine >= 0) o.mapping.photometric_iters = q.refine;
  for (const std::string& p : text::split(q.refine_params, ',')) {
    const std::string t = text::trim(p);
    if (t.empty()) continue;
    if (t != "appearance" && t != "means" && t != "all")
      throw std::runtime_error("--refine-params: '" + t + "' is not appearance|means|all");
    o.refine_params.push_back(t);
  }
  if (!text::trim(q.modes).empty()) {
    o.modes.clear();
    for (const std::string& m : text::split(q.modes, ',')) {
      const std::string t = text::trim(m);
      if (t != "uncertainty" && t != "isotropic" && t != "footprint")
        throw std::runtime_error("--modes: '" + t + "' is not uncertainty|isotropic|footprint");
      o.modes.push_back(t);
    }
  }
  const EurocReader probe(q.dataset);
  const std::string mav0 = probe.mav0Dir();
  o.truth_depth = [mav0](TimeNs t) {
    const fs::path p = fs::path(mav0) / "truth" / "depth" / (std::to_string(t) + ".bin");
    return fs::exists(p) ? sim::readDepthImage(p.string()) : cv::Mat();
  };
  fs::create_directories(q.out);
  const MapExperimentResult r = runMapExperiment(o);
  for (const std::string& w : r.warnings)
    std::fprintf(stderr, "gvio render: warning: %s\n", w.c_str());
  nlohmann::json j;
  j["dataset"] = q.dataset;
  j["keyframes"] = r.keyframes;
  j["eval_frames"] = r.eval_frames;
  j["points"] = r.points;
  j["isotropic_scale_m"] = r.isotropic_scale_m;
  j["mean_keyframe_ms"] = r.mean_keyframe_ms;
  j["verify"] = {{"checked", r.verify.checked},
                 {"accepted", r.verify.accepted},
                 {"invalid", r.verify.invalid},
                 {"rejected_uncertainty", r.verify.rejected_uncertainty},
                 {"rejected_epipolar", r.verify.rejected_epipolar},
                 {"rejected_depth", r.verify.rejected_depth}};
  const TriangulationCounts& t = r.triangulation;
  j["triangulation"] = {{"attempted", t.attempted},     {"ok", t.ok},
                        {"no_bearing", t.no_bearing},   {"dlt_failed", t.dlt_failed},
                        {"depth_range", t.depth_range}, {"ill_conditioned", t.ill_conditioned}};
  std::printf("gvio render --compare: %d keyframes, %zu points, held-out frames %zu\n", r.keyframes,
              r.points, r.eval_frames.size());
  std::printf("%-12s %9s %8s %8s %7s %8s %11s %11s %9s %9s\n", "mode", "gaussians", "PSNR_dB",
              "PSNRcov", "SSIM", "covered", "surf_mean_m", "surf_med_m", "inside95", "scale95");
  for (const ModeScore& m : r.modes) {
    nlohmann::json mj = scoresJson(m.render);
    mj["gaussians"] = m.gaussians;
    if (r.has_truth) {
      mj["surface_error"] = {{"mean_m", m.surface.mean_m},
                             {"median_m", m.surface.median_m},
                             {"rmse_m", m.surface.rmse_m},
                             {"evaluated", m.surface.evaluated},
                             {"mean_certain_half_m", m.surface.mean_certain_half_m},
                             {"median_certain_half_m", m.surface.median_certain_half_m},
                             {"total", m.surface.total}};
      if (m.coverage.evaluated > 0)
        mj["coverage_95"] = {{"inside", m.coverage.inside_95},
                             {"median_d2", m.coverage.median_d2},
                             {"scale_for_95", m.coverage.scale_for_95},
                             {"evaluated", m.coverage.evaluated}};
    }
    for (const RefinedScore& rs : m.refined) {
      nlohmann::json rj = scoresJson(rs.render);
      rj["iterations"] = rs.refine.iterations;
      rj["mean_iter_ms"] = rs.refine.mean_iter_ms;
      rj["loss"] = rs.refine.loss;
      rj["mean_shift_m"] = rs.refine.mean_shift_m;
      rj["mean_d2"] = rs.refine.mean_d2;
      rj["at_gate"] = rs.refine.at_gate;
      mj["refined"][rs.params] = rj;
    }
    j["modes"][m.mode] = mj;
    std::printf("%-12s %9zu %8.2f %8.2f %7.4f %8.3f %11.4f %11.4f %9.3f %9.2f\n", m.mode.c_str(),
                m.gaussians, m.render.mean_psnr, m.render.mean_psnr_covered, m.render.mean_ssim,
                m.render.mean_covered, m.surface.mean_m, m.surface.median_m, m.coverage.inside_95,
                m.coverage.scale_for_95);
    for (const RefinedScore& rs : m.refined)
      std::printf(
          "%-12s refined %s (%d steps, %.0f ms/step, loss %.5f -> %.5f, mean shift %.4f m): "
          "PSNR %.2f dB, PSNRcov %.2f, SSIM %.4f\n",
          "", rs.params.c_str(), rs.refine.iterations, rs.refine.mean_iter_ms,
          rs.refine.loss.empty() ? 0.0 : rs.refine.loss.front(),
          rs.refine.loss.empty() ? 0.0 : rs.refine.loss.back(), rs.refine.mean_shift_m,
          rs.render.mean_psnr, rs.render.mean_psnr_covered, rs.render.mean_ssim);
    if (m.surface.mean_certain_half_m > 0.0)
      std::printf("%-12s surface error of the more certain half: mean %.4f m, median %.4f m\n", "",
                  m.surface.mean_certain_half_m, m.surface.median_certain_half_m);
  }
  j["config"] = schema.values();
  writeJson(fs::path(q.out) / "comparison.json", j);
  return r.modes.empty() || r.keyframes == 0 ? 1 : 0;
}

}  // namespace

void addRender(CLI::App& app, ExitCode* rc) {
  auto q = std::make_shared<RenderRequest>();
  auto* cmd = app.add_subcommand("render",
                                 "Render a Gaussian map at dataset frames (PSNR/SSIM), "
                                 "or --compare uncertainty-aware vs isotropic maps");
  cmd->add_option("--map", q->map, "map.ply in the 3D Gaussian Splatting layout");
  cmd->add_option("--dataset", q->dataset, "EuRoC-layout dataset folder")->required();
  cmd->add_option("--trajectory", q->trajectory,
                  "poses (TUM or EuRoC GT CSV, body in world); --compare: default the GT");
  cmd->add_option("--frames", q->frames, "frames to render: '3,10,20-30' (default every 10th)");
  cmd->add_option("--out", q->out, "output folder")->required();
  cmd->add_flag("--compare", q->compare, "build and compare the maps (uncertainty/isotropic)");
  cmd->add_option("--keyframe-every", q->keyframe_every, "--compare: a keyframe every K frames")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--eval-frames", q->eval_frames, "--compare: at most N held-out frames")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-frames", q->max_frames, "--compare: use the first N frames (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--isotropic-scale", q->isotropic_scale,
                  "--compare: isotropic Gaussian size (m; default: the median footprint)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--refine", q->refine,
                  "--compare: photometric refinement steps per map (= mapping.photometric_iters; "
                  "each mode is scored before and after)");
  cmd->add_option("--refine-params", q->refine_params,
                  "--compare: refine each map once per entry, e.g. 'appearance,means,all' "
                  "(default: mapping.photometric_params); scored separately");
  cmd->add_option("--modes", q->modes,
                  "--compare: modes to build, e.g. 'uncertainty,isotropic' (default all three)");
  cmd->add_option("--set", q->sets, "override a mapping.* or frontend.* key: key=value");
  cmd->callback([q, rc] { rc->value = q->compare ? runCompare(*q) : runRender(*q); });
}

}  // namespace gvio::cli
