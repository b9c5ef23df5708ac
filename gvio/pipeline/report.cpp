#include "gvio/pipeline/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "gvio/core/atomic_file.hpp"
#include "gvio/eval/eval_json.hpp"
#include "gvio/eval/svg_plot.hpp"

namespace gvio {

nlohmann::json timersToJson(const TimerRegistry& timers) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, s] : timers.snapshot()) {
    j[name] = {{"count", s.count},
               {"mean_ms", s.mean_ms},
               {"std_ms", s.stdMs()},
               {"max_ms", s.max_ms},
               {"total_ms", s.total_ms}};
  }
  return j;
}

nlohmann::json frontendStatsToJson(const FrontendStats& s) {
  return {{"frames", s.frames},
          {"tracked_left", s.tracked_left},
          {"lost_left", s.lost_left},
          {"tracked_right", s.tracked_right},
          {"lost_right", s.lost_right},
          {"rejected_temporal_right", s.rejected_temporal_right},
          {"new_features", s.new_features},
          {"stereo_checked", s.stereo.checked},
          {"stereo_accepted", s.stereo.accepted},
          {"stereo_rejected_invalid", s.stereo.invalid},
          {"stereo_rejected_uncertainty", s.stereo.rejected_uncertainty},
          {"stereo_rejected_epipolar", s.stereo.rejected_epipolar},
          {"stereo_rejected_depth", s.stereo.rejected_depth},
          {"features_out", s.features},
          {"features_with_right", s.with_right},
          {"mean_features_per_frame", s.frames ? double(s.features) / s.frames : 0.0}};
}

nlohmann::json healthToJson(const RunHealth& h) {
  nlohmann::json j = {{"status", h.status},
                      {"diverged", h.diverged},
                      {"reasons", h.reasons},
                      {"max_speed_mps", h.max_speed_mps},
                      {"max_accel_mps2", h.max_accel_mps2},
                      {"nonfinite_poses", h.nonfinite_poses},
                      {"diverged_restarts", h.diverged_restarts},
                      {"restarts", h.backend.failures},
                      {"static_frames", h.backend.static_frames},
                      {"static_speed_violations", h.backend.static_speed_violations},
                      {"max_static_speed_mps", h.backend.max_static_speed},
                      {"outliers_dropped", h.backend.outliers_dropped},
                      {"thresholds",
                       {{"max_speed_mps", h.config.max_speed_mps},
                        {"max_accel_mps2", h.config.max_accel_mps2},
                        {"max_static_violations", h.config.max_static_violations},
                        {"max_relative_ate", h.config.max_relative_ate}}}};
  if (h.has_ground_truth)
    j["ground_truth"] = {{"ate_rmse_m", h.ate_rmse_m},
                         {"ate_max_m", h.ate_max_m},
                         {"path_length_m", h.gt_path_m},
                         {"relative_ate", h.relative_ate},
                         {"ok", h.ground_truth_ok}};
  return j;
}

nlohmann::json makeRunReport(const RunResult& r, const ConfigSchema& config,
                             const std::string& dataset, const AteResult* ate) {
  nlohmann::json j;
  j["dataset"] = dataset;
  j["partial"] = r.interrupted;
  if (r.interrupted) j["partial_reason"] = partialReason(r);
  if (!r.error.empty()) j["error"] = r.error;
  j["success"] = r.success;  // the paper's definition: poses for >= 90% of the frames
  {
    RunHealth h = r.health;
    if (ate) h = assessHealth(r.trajectory, r.health.backend, r.health.config, ate);
    j["health"] = healthToJson(h);
  }
  j["frames"] = {{"total", r.frames_total},
                 {"processed", r.frames_processed},
                 {"with_pose", r.frames_with_pose},
                 {"lost", r.frames_lost},
                 {"pose_ratio", r.frames_total ? double(r.frames_with_pose) / r.frames_total : 0}};
  j["failures"] = r.failures;
  j["failure_reasons"] = r.failure_reasons;
  j["segments"] = r.segments;
  j["continued_restarts"] = r.continued_restarts;
  j["initialization"] = {{"method", r.init_method}, {"time_s", r.init_time_s}};
  {
    nlohmann::json hist = nlohmann::json::array();
    for (const auto& [t, td] : r.time_offset_history) hist.push_back({t, td});
    j["calibration"] = {{"time_offset_s", r.time_offset_known_s + r.time_offset_s},
                        {"time_offset_estimated", r.time_offset_estimated},
                        {"time_offset_known_s", r.time_offset_known_s},
                        {"time_offset_online_s", r.time_offset_s},
                        {"time_offset_history", hist},
                        {"right_trigger_offset_s", r.right_trigger_offset_s},
                        {"convention",
                         "Kalibr: t_imu = t_cam + time_offset_s; history: [s since the first "
                         "frame, online estimate]"}};
  }
  j["wall_s"] = r.wall_s;
  j["fps"] = r.wall_s > 0 ? r.frames_processed / r.wall_s : 0.0;
  j["peak_memory_mib"] = r.peak_memory_mib;
  j["timing_ms"] = timersToJson(r.timers);
  j["features"] = frontendStatsToJson(r.frontend);
  j["dataset_warnings"] = r.dataset_warnings;
  nlohmann::json cfg = nlohmann::json::object();
  for (const auto& [k, v] : config.values()) cfg[k] = v;
  j["config"] = cfg;
  if (ate) {
    j["ate_rmse_m"] = ate->trans_m.rmse;
    j["eval"] = evalToJson(*ate);
  }
  return j;
}

namespace {

nlohmann::json mappingJson(const RunResult& r, const std::string& ply) {
  nlohmann::json m = {
      {"mapped_frames", r.mapped_frames}, {"gaussians", r.mapper->map().size()}, {"ply", ply}};
  const MapRefinement& mr = r.mapper->refinement();
  if (mr.done) {
    const RefineStats& st = mr.stats;
    m["refinement"] = {{"params", r.mapper->config().photometric_params},
                       {"iterations", st.iterations},
                       {"keyframes_kept", mr.keyframes_kept},
                       {"keyframes_seen", mr.keyframes_seen},
                       {"image_size", {mr.image_width, mr.image_height}},
                       {"keyframe_psnr_before_db", mr.psnr_before_db},
                       {"keyframe_psnr_after_db", mr.psnr_after_db},
                       {"mean_iter_ms", st.mean_iter_ms},
                       {"total_ms", mr.total_ms},
                       {"loss_first", st.loss.empty() ? 0.0 : st.loss.front()},
                       {"loss_last", st.loss.empty() ? 0.0 : st.loss.back()},
                       {"mean_shift_m", st.mean_shift_m},
                       {"mean_d2", st.mean_d2},
                       {"at_gate", st.at_gate}};
  }
  return m;
}

// Runs one writer; on failure records the error (the path stays "": never "wrote" it).
void tryWrite(const std::string& path, std::string* written, std::vector<std::string>* errors,
              const std::function<void()>& write) {
  try {
    write();
    *written = path;
  } catch (const std::exception& e) {
    errors->push_back(e.what());
  }
}

}  // namespace

std::string framesCsv(const std::vector<FrameRecord>& frames) {
  std::string out =
      "t_s,pose,first_pose,restart,features,tracked,new,with_right,stereo_checked,"
      "stereo_accepted,rej_uncertainty,rej_epipolar,rej_depth,rej_invalid,frontend_ms,"
      "backend_ms\n";
  char buf[320];
  for (const FrameRecord& f : frames) {
    const FrontendStats& s = f.frontend;
    std::snprintf(buf, sizeof(buf), "%.9f,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%.3f,%.3f\n",
                  nsToSec(f.t), f.has_pose, f.first_pose, f.restart, s.features, s.tracked_left,
                  s.new_features, s.with_right, s.stereo.checked, s.stereo.accepted,
                  s.stereo.rejected_uncertainty, s.stereo.rejected_epipolar,
                  s.stereo.rejected_depth, s.stereo.invalid, s.total_ms, f.backend_ms);
    out += buf;
  }
  return out;
}

void writeLandmarksPly(const std::string& path, const std::unordered_map<int64_t, Vec3>& lms) {
  std::vector<int64_t> ids;
  ids.reserve(lms.size());
  for (const auto& kv : lms) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\ncomment gvio landmarks (world)\n"
      "element vertex " +
      std::to_string(ids.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  const size_t header = bytes.size();
  bytes.resize(header + ids.size() * 12);
  char* p = bytes.data() + header;
  for (int64_t id : ids) {  // the hosts gvio supports are little endian (x86-64, arm64)
    const Vec3& x = lms.at(id);
    const float v[3] = {float(x.x()), float(x.y()), float(x.z())};
    std::memcpy(p, v, sizeof(v));
    p += sizeof(v);
  }
  writeFileAtomic(path, bytes);
}

std::string trajectoryCovText(const std::vector<StampedPose>& poses, const std::vector<Mat6>& cov,
                              const std::vector<std::string>& header) {
  std::string out;
  for (const auto& h : header) out += "# " + h + "\n";
  char buf[64];
  for (size_t i = 0; i < poses.size() && i < cov.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "%.9f", nsToSec(poses[i].t));
    out += buf;
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) {
        const double v = cov[i](r, c);
        if (std::isfinite(v)) {
          std::snprintf(buf, sizeof(buf), " %.6e", v);
          out += buf;
        } else {
          out += " nan";
        }
      }
    out += "\n";
  }
  return out;
}

nlohmann::json poseCovarianceSummary(const std::vector<Mat6>& cov) {
  std::vector<double> pos, rot;
  for (const Mat6& C : cov) {
    if (!C.allFinite()) continue;
    pos.push_back(std::sqrt(std::max(0.0, C.topLeftCorner<3, 3>().trace())));
    rot.push_back(std::sqrt(std::max(0.0, C.bottomRightCorner<3, 3>().trace())) * 180.0 / M_PI);
  }
  nlohmann::json j;
  j["poses"] = cov.size();
  j["with_covariance"] = pos.size();
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  if (!pos.empty()) {
    j["position_sigma_m"] = {{"median", median(pos)},
                             {"max", *std::max_element(pos.begin(), pos.end())}};
    j["rotation_sigma_deg"] = {{"median", median(rot)},
                               {"max", *std::max_element(rot.begin(), rot.end())}};
  }
  j["file"] = "trajectory_cov.txt";
  return j;
}

RunOutputs writeRunOutputs(const std::string& out_dir, const RunResult& r,
                           const ConfigSchema& config, const std::string& dataset,
                           const std::string& gt_path, const nlohmann::json& extra) {
  namespace fs = std::filesystem;
  RunOutputs o;
  try {
    ensureWritableDir(out_dir);
  } catch (const std::exception& e) {
    o.errors.push_back(e.what());
    return o;
  }
  const auto in_out = [&](const char* name) { return (fs::path(out_dir) / name).string(); };
  std::vector<std::string> header = {"gvio trajectory: t[s] x y z qx qy qz qw (body in world)"};
  if (r.interrupted) header.push_back("partial: true (" + partialReason(r) + ")");
  tryWrite(in_out("trajectory.txt"), &o.trajectory, &o.errors,
           [&] { writeTumTrajectory(in_out("trajectory.txt"), r.trajectory, header); });
  if (!r.trajectory_cov.empty()) {
    std::vector<std::string> cov_header = {
        "gvio pose covariance: t[s] then the upper triangle (row by row) of the 6x6 covariance "
        "of (x y z rx ry rz), m^2 and rad^2, perturbations in the world frame: p = p_est + dp, "
        "R = Exp(dtheta) R_est"};
    if (r.interrupted) cov_header.push_back("partial: true (" + partialReason(r) + ")");
    tryWrite(in_out("trajectory_cov.txt"), &o.trajectory_cov, &o.errors, [&] {
      writeFileAtomic(in_out("trajectory_cov.txt"),
                      trajectoryCovText(r.trajectory, r.trajectory_cov, cov_header));
    });
  }
  tryWrite(in_out("frames.csv"), &o.frames, &o.errors,
           [&] { writeFileAtomic(in_out("frames.csv"), framesCsv(r.frame_log)); });
  tryWrite(in_out("landmarks.ply"), &o.landmarks, &o.errors,
           [&] { writeLandmarksPly(in_out("landmarks.ply"), r.landmarks); });

  std::string eval_error;
  if (!gt_path.empty()) {
    try {
      EvalOptions opt;
      opt.rpe_deltas_m = {1.0, 5.0};
      o.ate = evaluateAte(readTrajectory(gt_path), r.trajectory, opt);
    } catch (const std::exception& e) {
      eval_error = e.what();
      std::fprintf(stderr, "gvio: evaluation failed: %s\n", e.what());
    }
  }
  if (o.ate) {
    tryWrite(in_out("eval.json"), &o.eval_json, &o.errors,
             [&] { writeEvalJson(in_out("eval.json"), *o.ate); });
    tryWrite(in_out("trajectory.svg"), &o.plot, &o.errors, [&] {
      writeTrajectorySvg(in_out("trajectory.svg"), *o.ate,
                         dataset + (r.interrupted ? " (partial)" : ""));
    });
  }
  nlohmann::json rep = makeRunReport(r, config, dataset, o.ate ? &*o.ate : nullptr);
  if (!gt_path.empty()) rep["ground_truth"] = gt_path;
  if (!eval_error.empty()) rep["eval_error"] = eval_error;
  if (!r.trajectory_cov.empty()) rep["pose_covariance"] = poseCovarianceSummary(r.trajectory_cov);
  if (extra.is_object())
    for (const auto& [key, value] : extra.items()) rep[key] = value;
  if (r.mapper) {
    tryWrite(in_out("map.ply"), &o.map, &o.errors, [&] { r.mapper->writePly(in_out("map.ply")); });
    rep["mapping"] = mappingJson(r, o.map);
  }
  if (!o.errors.empty()) rep["write_errors"] = o.errors;
  tryWrite(in_out("report.json"), &o.report, &o.errors,
           [&] { writeFileAtomic(in_out("report.json"), rep.dump(2) + "\n"); });
  tryWrite(in_out("config.yaml"), &o.config, &o.errors, [&] {
    writeFileAtomic(in_out("config.yaml"), "# resolved gvio configuration\n" + config.toYaml());
  });
  return o;
}

std::string partialReason(const RunResult& r) {
  if (!r.error.empty()) return "stopped by an error: " + r.error;
  return "interrupted before the end of the dataset";
}

std::string runSummary(const RunResult& r, const AteResult* ate) {
  char buf[512];
  std::string s;
  std::snprintf(
      buf, sizeof(buf),
      "frames: %zu processed of %zu, %zu with a pose, %d restart(s)%s\n"
      "init: %s after %.2f s; wall %.1f s (%.1f fps), peak memory %.0f MiB\n",
      r.frames_processed, r.frames_total, r.frames_with_pose, r.failures,
      r.interrupted ? (r.error.empty() ? " [PARTIAL: interrupted]" : " [PARTIAL: error]") : "",
      r.init_method.empty() ? "never" : r.init_method.c_str(), r.init_time_s, r.wall_s,
      r.wall_s > 0 ? r.frames_processed / r.wall_s : 0.0, r.peak_memory_mib);
  s += buf;
  if (r.time_offset_estimated || r.time_offset_known_s != 0.0) {
    std::snprintf(
        buf, sizeof(buf), "camera-IMU time offset: %+.2f ms (%s), right camera delay %+.2f ms\n",
        1e3 * (r.time_offset_known_s + r.time_offset_s),
        r.time_offset_estimated ? "estimated online" : "given", 1e3 * r.right_trigger_offset_s);
    s += buf;
  }
  s += std::string("status: ") + (r.success ? "SUCCESS" : "FAILED") +
       " (poses for >= success_min_ratio of the frames)\n";
  const RunHealth h =
      ate ? assessHealth(r.trajectory, r.health.backend, r.health.config, ate) : r.health;
  s += "health: " + h.status;
  for (size_t i = 0; i < h.reasons.size(); ++i) s += (i ? "; " : " (") + h.reasons[i];
  s += h.reasons.empty() ? "\n" : ")\n";
  if (h.has_ground_truth) {
    std::snprintf(buf, sizeof(buf), "ground truth: ATE %.4f m over a %.1f m path (%.2f%%, %s)\n",
                  h.ate_rmse_m, h.gt_path_m, 100.0 * h.relative_ate,
                  h.ground_truth_ok ? "ok" : "BROKEN");
    s += buf;
  }
  if (ate) {
    std::snprintf(buf, sizeof(buf), "ATE (%s): rmse %.4f m, mean %.4f, max %.4f over %zu poses\n",
                  alignmentName(ate->align).c_str(), ate->trans_m.rmse, ate->trans_m.mean,
                  ate->trans_m.max, ate->matched);
    s += buf;
  }
  if (r.mapper) {
    std::snprintf(buf, sizeof(buf), "mapping: %d frames mapped, %zu Gaussians\n", r.mapped_frames,
                  r.mapper->map().size());
    s += buf;
    const MapRefinement& mr = r.mapper->refinement();
    if (mr.done) {
      std::snprintf(buf, sizeof(buf),
                    "map refinement (%s): %d steps on %d of %d keyframes (%dx%d), %.0f ms/step; "
                    "keyframe PSNR %.2f -> %.2f dB\n",
                    r.mapper->config().photometric_params.c_str(), mr.stats.iterations,
                    mr.keyframes_kept, mr.keyframes_seen, mr.image_width, mr.image_height,
                    mr.stats.mean_iter_ms, mr.psnr_before_db, mr.psnr_after_db);
      s += buf;
    }
  }
  s += "timing (ms per call):\n";
  for (const auto& [name, t] : r.timers.snapshot()) {
    std::snprintf(buf, sizeof(buf), "  %-32s mean %7.2f  std %7.2f  max %7.2f  (n=%ld)\n",
                  name.c_str(), t.mean_ms, t.stdMs(), t.max_ms, t.count);
    s += buf;
  }
  return s;
}

}  // namespace gvio
