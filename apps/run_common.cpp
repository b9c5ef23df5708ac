#include "apps/run_common.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "gvio/io/euroc_reader.hpp"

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

std::unique_ptr<DatasetReader> openDataset(const std::string& path) {
  if (!fs::exists(path)) throw std::runtime_error(path + ": dataset not found");
  return std::make_unique<EurocReader>(path);
}

std::string configDir() {
  if (const char* env = std::getenv("GVIO_CONFIG_DIR")) return env;
  return GVIO_DEFAULT_CONFIG_DIR;
}

std::string defaultPreset(const std::string& dataset) {
  // The simulator leaves a README.md naming itself beside mav0/.
  bool simulated = false;
  for (const fs::path p : {fs::path(dataset) / "README.md", fs::path(dataset) / ".." / "README.md"}) {
    std::ifstream in(p);
    std::string first;
    if (in && std::getline(in, first) && first.find("gvio sim") != std::string::npos) simulated = true;
  }
  const fs::path preset = fs::path(configDir()) / (simulated ? "sim.yaml" : "euroc.yaml");
  return fs::exists(preset) ? preset.string() : "";
}

RunOutcome runDataset(const RunRequest& req, const std::atomic<bool>* stop) {
  RunOutcome out;
  SystemConfig cfg;
  out.preset_used = req.preset.empty() ? defaultPreset(req.dataset) : req.preset;
  ConfigSchema schema = loadSystemConfig(&cfg, out.preset_used, req.overrides);
  if (req.quiet) cfg.pipeline.progress = false;
  auto reader = openDataset(req.dataset);
  for (const auto& w : reader->warnings()) std::fprintf(stderr, "gvio: warning: %s\n", w.c_str());
  std::string gt = req.gt;
  if (gt.empty() && reader->groundTruthPath()) gt = *reader->groundTruthPath();
  Runner runner(cfg, reader->calibration());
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
