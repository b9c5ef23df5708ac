#pragma once
// What `gvio run --out DIR` writes: trajectory.txt (TUM, body in world), report.json
// (timings, counts, memory, success, resolved config, ATE), config.yaml, and with ground
// truth eval.json and trajectory.svg. Interrupted runs are marked partial in every file.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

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
  // Paths written ("" if not).
  std::string trajectory, report, config, eval_json, plot, map, frames, landmarks, html,
      trajectory_cov;
  std::optional<AteResult> ate;
  // Files that could not be written (full disk, folder not writable), one message each
  // naming the file; their paths above stay "".
  std::vector<std::string> errors;
};

// frames.csv: one row per processed frame (FrameRecord), the header names the columns:
//   t_s (the frame's stamp, 9 decimals), pose (1: a tracking pose), first_pose, restart,
//   features, tracked, new, with_right, stereo_checked, stereo_accepted, rej_uncertainty,
//   rej_epipolar, rej_depth, rej_invalid, frontend_ms, backend_ms.
std::string framesCsv(const std::vector<FrameRecord>& frames);
// landmarks.ply: the back-end's sparse map (RunResult::landmarks), binary little-endian
// float x y z per vertex, sorted by landmark id.
void writeLandmarksPly(const std::string& path, const std::unordered_map<int64_t, Vec3>& lms);

// trajectory_cov.txt: one row per pose of trajectory.txt (same order and stamps): t[s] then
// the 21 entries of the upper triangle of the pose's 6x6 covariance, row by row (c00 c01 ..
// c05 c11 .. c15 .. c55) over (x, y, z, rx, ry, rz): position in m^2, rotation in rad^2, both
// perturbations in the world frame (p = p_est + dp, R = Exp(dtheta) R_est); "nan" where the
// back-end gave none. Comment lines start with '#'.
std::string trajectoryCovText(const std::vector<StampedPose>& poses, const std::vector<Mat6>& cov,
                              const std::vector<std::string>& header);
// report.json's "pose_covariance": poses with a covariance, median and max of the position
// sigma sqrt(trace C_pp) (m) and of the rotation sigma sqrt(trace C_rr) (deg).
nlohmann::json poseCovarianceSummary(const std::vector<Mat6>& cov);

// Why a partial run stopped: the error that ended it, or the interruption (SIGINT/SIGTERM).
std::string partialReason(const RunResult& r);

// Evaluates against `gt_path` when given (errors in the evaluation are reported on stderr
// and in the report, never lose the trajectory). Every file goes through AtomicFile
// (gvio/core/atomic_file.hpp); one that fails is listed in `errors` (and in report.json's
// "write_errors" when that one can still be written), the others are still written.
// `extra`'s keys are added to report.json (gvio ros: "ros").
RunOutputs writeRunOutputs(const std::string& out_dir, const RunResult& r,
                           const ConfigSchema& config, const std::string& dataset,
                           const std::string& gt_path,
                           const nlohmann::json& extra = nlohmann::json::object());

// A short human summary: frames, success, ATE, the main timers.
std::string runSummary(const RunResult& r, const AteResult* ate);

}  // namespace gvio
