#pragma once
// What `gvio run --out DIR` writes: trajectory.txt (TUM, body in world), report.json
// (timings, counts, memory, success, resolved config, ATE), config.yaml, and with ground
// truth eval.json and trajectory.svg. Interrupted runs are marked partial in every file.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "gvio/core/config.hpp"
#include "gvio/eval/ate.hpp"
#include "gvio/pipeline/runner.hpp"

namespace gvio {

nlohmann::json timersToJson(const TimerRegistry& timers);
nlohmann::json frontendStatsToJson(const FrontendStats& s);
nlohmann::json healthToJson(const RunHealth& h);
nlohmann::json makeRunReport(const RunResult& r, const ConfigSchema& config,
                             const std::string& dataset, const AteResult* ate);

struct RunOutputs {
  std::string trajectory, report, config, eval_json, plot, map;  // paths written ("" if not)
  std::optional<AteResult> ate;
};

// Evaluates against `gt_path` when given (errors in the evaluation are reported on stderr
// and in the report, never lose the trajectory).
RunOutputs writeRunOutputs(const std::string& out_dir, const RunResult& r,
                           const ConfigSchema& config, const std::string& dataset,
                           const std::string& gt_path);

// A short human summary: frames, success, ATE, the main timers.
std::string runSummary(const RunResult& r, const AteResult* ate);

}  // namespace gvio
