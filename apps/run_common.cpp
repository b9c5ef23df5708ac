#include "apps/run_common.hpp"

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/learned_hooks.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/core/install_dir.hpp"
#include "gvio/io/dataset_open.hpp"
#include "gvio/report/html_report.hpp"

#ifndef GVIO_DEFAULT_WEB_DIR
#define GVIO_DEFAULT_WEB_DIR "web"
#endif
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

namespace {
// <prefix>/share/gvio/<sub> beside an installed binary (<prefix>/bin/gvio), else "".
std::string installedDataDir(const char* sub) {
  const std::string share = installedShareDir();
  if (share.empty()) return "";
  std::error_code ec;
  const fs::path d = fs::path(share) / sub;
  return fs::is_directory(d, ec) ? d.string() : "";
}
}  // namespace

std::string configDir() {
  if (const char* env = std::getenv("GVIO_CONFIG_DIR")) return env;
  const std::string installed = installedDataDir("configs");
  return installed.empty() ? GVIO_DEFAULT_CONFIG_DIR : installed;
}

std::string webDir() {
  if (const char* env = std::getenv("GVIO_WEB_DIR")) return env;
  const std::string installed = installedDataDir("web");
  return installed.empty() ? GVIO_DEFAULT_WEB_DIR : installed;
}

void writeHtmlInto(const std::string& dir, RunOutputs* o) {
  HtmlReportOptions opt;
  opt.web_dir = webDir();
  try {
    o->html = writeRunHtmlReport(dir, opt);
  } catch (const MissingWebAssets& e) {
    std::fprintf(stderr, "gvio: warning: report.html not written: %s\n", e.what());
  } catch (const std::exception& e) {
    o->errors.push_back(std::string("report.html not written: ") + e.what());
  }
}

std::string defaultPreset(const std::string& dataset) {
  // The simulator leaves a README.md naming itself beside mav0/ (or beside its bag).
  bool simulated = false;
  const fs::path folder =
      fs::is_regular_file(dataset) ? fs::path(dataset).parent_path() : fs::path(dataset);
  for (const fs::path& p : {folder / "README.md", folder / ".." / "README.md"}) {
    std::ifstream in(p);
    std::string first;
    if (in && std::getline(in, first) && first.find("gvio sim") != std::string::npos)
      simulated = true;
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

namespace {

bool overridden(const std::vector<std::string>& overrides, const std::string& key) {
  for (const auto& o : overrides)
    if (o.rfind(key + "=", 0) == 0) return true;
  return false;
}

// docs/datasets.md: a bag's calibration comes from camchain.yaml / imu.yaml beside it. The
// preset gvio picked by itself (viode.yaml for any bag) must not hide them; a preset named
// with --config and --set dataset.calibration=... still win.
void preferFilesBesideBag(const RunRequest& req, const std::string& format, DatasetConfig* d) {
  if (!req.preset.empty() || format != "rosbag") return;
  fs::path bag(req.dataset);
  if (fs::is_directory(bag))
    for (const auto& e : fs::directory_iterator(bag))
      if (e.is_regular_file() && e.path().extension() == ".bag") bag = e.path();
  const fs::path dir = bag.parent_path();
  for (const fs::path& c : {fs::path(bag.string() + ".camchain.yaml"), dir / "camchain.yaml"}) {
    if (d->calibration.empty() || overridden(req.overrides, "dataset.calibration") ||
        !fs::is_regular_file(c))
      continue;
    std::fprintf(stderr, "gvio: note: using %s beside the bag (not the preset's %s)\n",
                 c.string().c_str(), d->calibration.c_str());
    d->calibration.clear();
  }
  for (const fs::path& c : {fs::path(bag.string() + ".imu.yaml"), dir / "imu.yaml"}) {
    if (!fs::is_regular_file(c) || overridden(req.overrides, "dataset.imu_calibration")) continue;
    d->imu_calibration.clear();
    // The preset's IMU noise values would replace the file's: the file beside the bag wins.
    for (auto [key, v] : {std::pair{"dataset.imu_gyro_noise_density", &d->imu_gyro_noise_density},
                          {"dataset.imu_gyro_random_walk", &d->imu_gyro_random_walk},
                          {"dataset.imu_accel_noise_density", &d->imu_accel_noise_density},
                          {"dataset.imu_accel_random_walk", &d->imu_accel_random_walk}})
      if (!overridden(req.overrides, key)) *v = 0.0;
    break;
  }
}

// The ground truth: --gt must read (checked now, not after the run); the dataset's own is
// used when it reads, else the run goes on without evaluation (a warning says why).
std::string checkedGroundTruth(const RunRequest& req, const DatasetReader& reader) {
  if (!req.gt.empty()) {
    if (!fs::is_regular_file(req.gt)) throw std::runtime_error(req.gt + ": --gt file not found");
    readTrajectory(req.gt);  // throws "FILE:LINE: what is wrong"
    return req.gt;
  }
  if (!reader.groundTruthPath()) return "";
  try {
    readTrajectory(*reader.groundTruthPath());
  } catch (const std::exception& e) {
    std::fprintf(stderr,
                 "gvio: warning: the dataset's ground truth is unusable, no evaluation: %s\n",
                 e.what());
    return "";
  }
  return *reader.groundTruthPath();
}

}  // namespace

RunOutcome runDataset(const RunRequest& req, const std::atomic<bool>* stop) {
  RunOutcome out;
  SystemConfig cfg;
  out.preset_used = req.preset.empty() ? defaultPreset(req.dataset) : req.preset;
  ConfigSchema schema = loadSystemConfig(&cfg, out.preset_used, req.overrides);
  if (req.quiet) cfg.pipeline.progress = false;
  if (!req.no_write) ensureWritableDir(req.out_dir, "--out folder");
  if (!fs::exists(req.dataset)) throw std::runtime_error(req.dataset + ": dataset not found");
  if (cfg.dataset.format == "auto" || cfg.dataset.format == "rosbag")
    preferFilesBesideBag(req, detectDatasetFormat(req.dataset), &cfg.dataset);
  auto reader = cli::openDataset(req.dataset, cfg.dataset);
  const std::vector<std::string> open_warnings = reader->warnings();
  for (const auto& w : open_warnings) std::fprintf(stderr, "gvio: warning: %s\n", w.c_str());
  std::string gt = checkedGroundTruth(req, *reader);
  if (req.gt.empty() && !gt.empty()) {
    // Ground truth the reader converted (a bag's /odometry, 4Seasons' GNSS poses in the IMU
    // frame) lives in a temporary file: keep a copy with the outputs, for `gvio eval`.
    const std::string ds = fs::weakly_canonical(req.dataset).string();
    if (!req.no_write && fs::weakly_canonical(gt).string().rfind(ds, 0) != 0) {
      const fs::path copy = fs::path(req.out_dir) / "groundtruth.txt";
      std::ifstream in(gt, std::ios::binary);
      std::stringstream bytes;
      bytes << in.rdbuf();
      writeFileAtomic(copy.string(), bytes.str());
      gt = copy.string();
    }
  }
  Runner runner(cfg, reader->calibration());
  const LearnedHooks learned = learnedHooks(cfg.searaft);
  runner.setLearned(learned.stereo, learned.temporal);
  out.result = runner.run(*reader, stop);
  // Problems met while streaming (an undecodable image) were counted in the reader; name them
  // on the console too, not only in report.json.
  for (const auto& w : out.result.dataset_warnings)
    if (std::find(open_warnings.begin(), open_warnings.end(), w) == open_warnings.end())
      std::fprintf(stderr, "gvio: warning: %s\n", w.c_str());
  if (!req.no_write) {
    out.outputs = writeRunOutputs(req.out_dir, out.result, schema, req.dataset, gt);
    if (req.html && !out.outputs.report.empty()) writeHtmlInto(req.out_dir, &out.outputs);
  } else if (!gt.empty()) {
    try {
      out.outputs.ate = evaluateAte(readTrajectory(gt), out.result.trajectory, EvalOptions{});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "gvio: evaluation failed: %s\n", e.what());
    }
  }
  return out;
}

int reportOutcome(const RunOutcome& o, const std::string& prefix) {
  std::printf("%s", runSummary(o.result, o.outputs.ate ? &*o.outputs.ate : nullptr).c_str());
  std::string wrote;
  for (const std::string* p :
       {&o.outputs.trajectory, &o.outputs.trajectory_cov, &o.outputs.report, &o.outputs.config,
        &o.outputs.eval_json, &o.outputs.plot, &o.outputs.map, &o.outputs.frames,
        &o.outputs.landmarks, &o.outputs.html})
    if (!p->empty()) wrote += (wrote.empty() ? "" : ", ") + *p;
  if (!wrote.empty()) std::printf("%swrote %s\n", prefix.c_str(), wrote.c_str());
  std::fflush(stdout);
  for (const auto& e : o.outputs.errors) std::fprintf(stderr, "gvio: error: %s\n", e.c_str());
  if (!o.result.error.empty())
    std::fprintf(stderr, "gvio: error: the run stopped after %zu frames: %s\n",
                 o.result.frames_processed, o.result.error.c_str());
  if (!o.outputs.errors.empty() || !o.result.error.empty()) return 1;
  return o.result.interrupted ? 130 : (o.result.success ? 0 : 3);
}

}  // namespace gvio::cli
