// gvio eval --gt FILE --est FILE [--align se3|sim3|none] [--max-dt S] [--rpe-deltas LIST]
//           [--json FILE] [--plot FILE.svg]
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "apps/commands.hpp"
#include "gvio/eval/ate.hpp"
#include "gvio/eval/eval_json.hpp"
#include "gvio/eval/svg_plot.hpp"
#include "gvio/io/text_util.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio::cli {

namespace {

struct EvalRequest {
  std::string gt, est, align = "se3", association = "evo", json, plot, rpe_deltas;
  double max_dt = 0.01;
};

std::vector<double> parseDeltas(const std::string& list) {
  std::vector<double> out;
  if (text::trim(list).empty()) return out;
  for (const std::string& f : text::split(list, ',')) {
    double v = 0;
    if (!text::parseDouble(f, &v) || !(v > 0) || !std::isfinite(v)) {
      throw std::runtime_error("--rpe-deltas: '" + f + "' is not a positive distance in metres");
    }
    out.push_back(v);
  }
  return out;
}

void printSummary(const EvalRequest& q, const AteResult& r) {
  std::printf("gvio eval: %s vs %s\n", q.est.c_str(), q.gt.c_str());
  std::printf(
      "  matched   %zu of %zu estimated poses (ground truth: %zu), max_dt %.4f s, %s rule\n",
      r.matched, r.est_poses, r.gt_poses, r.max_dt_s, associationRuleName(r.association).c_str());
  std::printf("  align     %s, scale %.6f\n", alignmentName(r.align).c_str(), r.T_gt_est.scale);
  const ErrorStats& e = r.trans_m;
  std::printf("  ATE [m]   rmse %.6f  mean %.6f  median %.6f  std %.6f  min %.6f  max %.6f\n",
              e.rmse, e.mean, e.median, e.std, e.min, e.max);
  std::printf("  rot [deg] rmse %.4f  mean %.4f  max %.4f\n", r.rot_deg.rmse, r.rot_deg.mean,
              r.rot_deg.max);
  for (const RpeResult& p : r.rpe) {
    if (p.trans_m.count == 0) {
      std::printf("  RPE %6.2f m: no segment that long\n", p.delta_m);
      continue;
    }
    std::printf("  RPE %6.2f m: trans rmse %.4f m (mean %.3f %%), rot rmse %.4f deg, %zu pairs\n",
                p.delta_m, p.trans_m.rmse, p.trans_mean_pct, p.rot_deg.rmse, p.trans_m.count);
  }
}

int runEval(const EvalRequest& q) {
  EvalOptions opt;
  opt.align = parseAlignment(q.align);
  opt.association = parseAssociationRule(q.association);
  if (!(q.max_dt > 0) || !std::isfinite(q.max_dt)) {
    throw std::runtime_error("--max-dt must be a positive number of seconds");
  }
  opt.max_dt_s = q.max_dt;
  opt.rpe_deltas_m = parseDeltas(q.rpe_deltas);
  for (const std::string* f : {&q.gt, &q.est}) {
    if (!std::filesystem::is_regular_file(*f)) throw std::runtime_error(*f + ": no such file");
  }
  const std::vector<StampedPose> gt = readTrajectory(q.gt);
  const std::vector<StampedPose> est = readTrajectory(q.est);
  const AteResult r = evaluateAte(gt, est, opt);
  printSummary(q, r);
  if (!q.json.empty()) {
    writeEvalJson(q.json, r, {{"gt_file", q.gt}, {"est_file", q.est}});
    std::printf("wrote %s\n", q.json.c_str());
  }
  if (!q.plot.empty()) {
    const std::string title = std::filesystem::path(q.est).filename().string() + " vs " +
                              std::filesystem::path(q.gt).filename().string() + " (" +
                              alignmentName(r.align) + " aligned)";
    writeTrajectorySvg(q.plot, r, title);
    std::printf("wrote %s\n", q.plot.c_str());
  }
  return 0;
}

}  // namespace

void addEval(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand(
      "eval", "absolute (ATE) and relative (RPE) trajectory error against ground truth");
  auto q = std::make_shared<EvalRequest>();
  cmd->add_option("--gt", q->gt, "ground truth: TUM file or EuRoC CSV (detected by content)")
      ->required();
  cmd->add_option("--est", q->est, "estimate: TUM file or EuRoC CSV")->required();
  cmd->add_option("--align", q->align, "alignment: se3 (default), sim3 or none");
  cmd->add_option("--max-dt", q->max_dt, "association tolerance in seconds (default 0.01)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--association", q->association,
                  "evo (default: nearest stamp, as evo) or tum (greedy one-to-one, as TUM's "
                  "evaluate_ate.py, which uses --max-dt 0.02)");
  cmd->add_option("--rpe-deltas", q->rpe_deltas,
                  "comma-separated travelled distances in metres for RPE, e.g. 1,2,5");
  cmd->add_option("--json", q->json, "write the results as JSON");
  cmd->add_option("--plot", q->plot, "write a top view and error plot as SVG");
  cmd->callback([q, rc] {
    try {
      rc->value = runEval(*q);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "gvio eval: error: %s\n", e.what());
      rc->value = 1;
    }
  });
}

}  // namespace gvio::cli
