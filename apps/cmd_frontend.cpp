// gvio frontend --dataset DIR --out DIR [--frames N] [--draw] [--gyro-prior]
//                [--config FILE] [--set key=value ...]
// Runs the visual front-end alone on an EuRoC-layout dataset and writes, in --out:
//   frontend_stats.csv   one row per frame: counters and stage times (ms)
//   frontend_summary.json totals, timer table (mean/std/max ms), the resolved config
//   frontend_config.yaml the resolved front-end configuration
//   draw/tracks_NNNNNN.png, draw/stereo_NNNNNN.png with --draw (see gvio/frontend/frontend_draw.hpp)
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/commands.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/frontend/frontend.hpp"
#include "gvio/frontend/frontend_draw.hpp"
#include "gvio/io/euroc_reader.hpp"

namespace gvio::cli {
namespace {

namespace fs = std::filesystem;

struct FrontendRequest {
  std::string dataset, out, config;
  std::vector<std::string> sets;
  int frames = 0;
  bool draw = false;
  bool gyro_prior = false;
};

const char* kCsvHeader =
    "frame,t_ns,features,tracked_left,lost_left,new_features,with_right,tracked_right,"
    "lost_right,rejected_temporal_right,stereo_checked,stereo_accepted,stereo_invalid,"
    "rejected_uncertainty,rejected_epipolar,rejected_depth,detect_ms,temporal_ms,stereo_ms,"
    "verify_ms,total_ms\n";

void writeCsvRow(std::FILE* f, int index, TimeNs t, const FrontendStats& s) {
  std::fprintf(f, "%d,%lld,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f\n",
               index, static_cast<long long>(t), s.features, s.tracked_left, s.lost_left,
               s.new_features, s.with_right, s.tracked_right, s.lost_right,
               s.rejected_temporal_right, s.stereo.checked, s.stereo.accepted, s.stereo.invalid,
               s.stereo.rejected_uncertainty, s.stereo.rejected_epipolar,
               s.stereo.rejected_depth, s.detect_ms, s.temporal_ms, s.stereo_ms, s.verify_ms,
               s.total_ms);
}

nlohmann::json summaryJson(const Frontend& fe, const ConfigSchema& schema) {
  const FrontendStats& t = fe.totalStats();
  nlohmann::json j;
  j["frames"] = t.frames;
  j["matcher"] = fe.matcher().name();
  j["totals"] = {{"features", t.features},
                 {"tracked_left", t.tracked_left},
                 {"lost_left", t.lost_left},
                 {"new_features", t.new_features},
                 {"with_right", t.with_right},
                 {"tracked_right", t.tracked_right},
                 {"lost_right", t.lost_right},
                 {"rejected_temporal_right", t.rejected_temporal_right},
                 {"stereo_checked", t.stereo.checked},
                 {"stereo_accepted", t.stereo.accepted},
                 {"stereo_invalid", t.stereo.invalid},
                 {"rejected_uncertainty", t.stereo.rejected_uncertainty},
                 {"rejected_epipolar", t.stereo.rejected_epipolar},
                 {"rejected_depth", t.stereo.rejected_depth}};
  for (const auto& [name, s] : fe.timers().snapshot())
    j["timers_ms"][name] = {{"count", s.count}, {"mean", s.mean_ms}, {"std", s.stdMs()},
                            {"max", s.max_ms}};
  j["config"] = schema.values();
  return j;
}

// Gyro-only rotation of the left camera from frame k-1 to k (no bias: a tracking prior only).
Mat3 cameraRotation(const Mat3& dR_bkm1_bk, const SE3& T_b_c0) {
  const Mat3 R_b_c = T_b_c0.rotation();
  return R_b_c.transpose() * dR_bkm1_bk.transpose() * R_b_c;
}

int runFrontend(const FrontendRequest& q) {
  FrontendConfig cfg;
  ConfigSchema schema;
  bindFrontendConfig(schema, &cfg);
  if (!q.config.empty()) schema.loadYamlFile(q.config);
  for (const std::string& s : q.sets) schema.applyOverride(s);

  EurocReaderOptions opt;
  if (q.frames > 0) opt.max_frames = static_cast<size_t>(q.frames);
  EurocReader reader(q.dataset, opt);
  const RigCalibration& calib = reader.calibration();
  Frontend fe(cfg, calib.stereo);

  fs::create_directories(q.out);
  if (q.draw) fs::create_directories(fs::path(q.out) / "draw");
  // Written under a temporary name and renamed at the end: a failed run leaves no CSV that
  // looks complete.
  const fs::path csv = fs::path(q.out) / "frontend_stats.csv";
  const fs::path tmp = fs::path(q.out) / "frontend_stats.csv.partial";
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(tmp.c_str(), "w"), &std::fclose);
  if (!f) throw std::runtime_error("cannot write " + tmp.string());
  std::fputs(kCsvHeader, f.get());

  DatasetEvent ev;
  Mat3 dR = Mat3::Identity();
  TimeNs last_imu = -1;
  bool have_frame = false;
  while (reader.next(&ev)) {
    if (ev.type == DatasetEvent::Type::kImu) {
      // Integrate gyro between frames (rectangle rule), only after the first frame.
      if (have_frame && last_imu >= 0) dR = dR * so3::exp(ev.imu.gyro * nsToSec(ev.imu.t - last_imu));
      last_imu = ev.imu.t;
      continue;
    }
    std::optional<Mat3> prior;
    if (q.gyro_prior && have_frame) prior = cameraRotation(dR, calib.stereo.T_b_c(0));
    const FrameObservations obs = fe.process(ev.frame, prior);
    dR = Mat3::Identity();
    have_frame = true;
    writeCsvRow(f.get(), ev.frame.index, ev.frame.t, fe.lastStats());
    if (q.draw) {
      char name[64];
      std::snprintf(name, sizeof(name), "%06d.png", ev.frame.index);
      const fs::path d = fs::path(q.out) / "draw";
      cv::imwrite((d / (std::string("tracks_") + name)).string(),
                  drawTracks(ev.frame.left, obs, fe.lastDebug()));
      cv::imwrite((d / (std::string("stereo_") + name)).string(),
                  drawStereo(ev.frame.left, ev.frame.right, fe.lastDebug()));
    }
  }
  f.reset();
  fs::rename(tmp, csv);
  writeFileAtomic((fs::path(q.out) / "frontend_config.yaml").string(), schema.toYaml());
  writeFileAtomic((fs::path(q.out) / "frontend_summary.json").string(),
                  summaryJson(fe, schema).dump(2) + "\n");
  for (const std::string& w : reader.warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());

  const FrontendStats& t = fe.totalStats();
  if (t.frames == 0) throw std::runtime_error("no stereo frame in " + q.dataset);
  std::printf("gvio frontend: %d frames of %s, matcher %s\n", t.frames, reader.name().c_str(),
              fe.matcher().name().c_str());
  std::printf("  features/frame %.1f, with right %.1f%%, tracked/frame %.1f, new/frame %.1f\n",
              double(t.features) / t.frames, 100.0 * t.with_right / std::max(1, t.features),
              double(t.tracked_left) / t.frames, double(t.new_features) / t.frames);
  std::printf("  stereo: %d checked, %d accepted, rejected: uncertainty %d, epipolar %d, "
              "depth %d, invalid %d; temporal right rejected %d\n",
              t.stereo.checked, t.stereo.accepted, t.stereo.rejected_uncertainty,
              t.stereo.rejected_epipolar, t.stereo.rejected_depth, t.stereo.invalid,
              t.rejected_temporal_right);
  std::printf("%s", fe.timers().table().c_str());
  std::printf("  wrote %s\n", csv.c_str());
  return 0;
}

}  // namespace

void addFrontend(CLI::App& app, ExitCode* rc) {
  auto q = std::make_shared<FrontendRequest>();
  auto* cmd = app.add_subcommand("frontend", "run the visual front-end alone on a dataset");
  cmd->add_option("--dataset", q->dataset, "EuRoC/ASL sequence folder (or its mav0 folder)")
      ->required();
  cmd->add_option("--out", q->out, "output folder")->required();
  cmd->add_option("--frames", q->frames, "process at most N frames (default: all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--draw", q->draw, "write PNGs of tracks and stereo matches");
  cmd->add_flag("--gyro-prior", q->gyro_prior,
                "predict tracks from the integrated gyro rotation (no bias correction)");
  cmd->add_option("--config", q->config, "YAML with frontend.* keys");
  cmd->add_option("--set", q->sets, "override a key: frontend.stereo.matcher=klt");
  cmd->callback([q, rc] {
    try {
      rc->value = runFrontend(*q);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "gvio frontend: error: %s\n", e.what());
      rc->value = 1;
    }
  });
}

}  // namespace gvio::cli
