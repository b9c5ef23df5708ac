#include "apps/run_common.hpp"
#include "apps/learned_hooks.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "gvio/io/dataset_open.hpp"

#ifndef GVIO_DEFAULT_CONFIG_DIR
#define GVIO_DEFAULT_CONFIG_DIR "configs"
#endif

namespace gvio::cli {
namespace fs = std::filesystem;

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop.store(true); }
}  // namespace

const std::atomic<bool>* installStopHandler() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  return &g_stop;
}

std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetConfig& cfg) {
  if (!fs::exists(path)) throw std::runtime_error(path + ": dataset not found");
  return gvio::openDataset(path, cfg, configDir());
}

std::string configDir() {
  if (const char* env = std::getenv("GVIO_CONFIG_DIR")) return env;
  return GVIO_DEFAULT_CONFIG_DIR;
}

std::string defaultPreset(const std::string& dataset) {
  // The simulator leaves a README.md naming itself beside mav0/ (or beside its bag).
  bool simulated = false;
  const fs::path folder = fs::is_regular_file(dataset) ? fs::path(dataset).parent_path() : fs::path(dataset);
  for (const fs::path& p : {folder / "README.md", folder / ".." / "README.md"}) {
    std::ifstream in(p);
    std::string first;
    if (in && std::getline(in, first) && first.find("gvio sim") != std::string::npos) simulated = true;
  }
  std::string name = "euroc.yaml";
  if (simulated) {
    name = "sim.yaml";
  } else {
    std::string format;
    try {
      format = detectDatasetFormat(dataset);
    } catch (const std::exception&) {
    }
    if (format == "tumvi") name = "tumvi.yaml";
    if (format == "4seasons") name = "4seasons.yaml";
    if (format == "rosbag") name = "viode.yaml";
  }
  const fs::path preset = fs::path(configDir()) / name;
  return fs::exists(preset) ? preset.string() : "";
}

RunOutcome runDataset(const RunRequest& req, const std::atomic<bool>* stop) {
  RunOutcome out;
  SystemConfig cfg;
  out.preset_used = req.preset.empty() ? defaultPreset(req.dataset) : req.preset;
  ConfigSchema schema = loadSystemConfig(&cfg, out.preset_used, req.overrides);
  if (req.quiet) cfg.pipeline.progress = false;
  auto reader = cli::openDataset(req.dataset, cfg.dataset);
  for (const auto& w : reader->warnings()) std::fprintf(stderr, "gvio: warning: %s\n", w.c_str());
  std::string gt = req.gt;
  if (gt.empty() && reader->groundTruthPath()) {
    gt = *reader->groundTruthPath();
    // Ground truth the reader converted (a bag's /odometry, 4Seasons' GNSS poses in the IMU
    // frame) lives in a temporary file: keep a copy with the outputs, for `gvio eval`.
    const std::string ds = fs::weakly_canonical(req.dataset).string();
    if (!req.no_write && fs::weakly_canonical(gt).string().rfind(ds, 0) != 0) {
      fs::create_directories(req.out_dir);
      const fs::path copy = fs::path(req.out_dir) / "groundtruth.txt";
      fs::copy_file(gt, copy, fs::copy_options::overwrite_existing);
      gt = copy.string();
    }
  }
  Runner runner(cfg, reader->calibration());
  const LearnedHooks learned = learnedHooks(cfg.searaft);
  runner.setLearned(learned.stereo, learned.temporal);
  out.result = runner.run(*reader, stop);
  if (!req.no_write) {
    out.outputs = writeRunOutputs(req.out_dir, out.result, schema, req.dataset, gt);
  } else if (!gt.empty()) {
    try {
      out.outputs.ate = evaluateAte(readTrajectory(gt), out.result.trajectory, EvalOptions{});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "gvio: evaluation failed: %s\n", e.what());
    }
  }
  return out;
}

}  // namespace gvio::cli
