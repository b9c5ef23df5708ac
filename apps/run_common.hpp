#pragma once
// Shared by `gvio run`, `gvio demo` and `gvio bench`: open a dataset, resolve the
// configuration (preset, then overrides), run the pipeline, write the outputs.
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "gvio/io/dataset.hpp"
#include "gvio/pipeline/report.hpp"
#include "gvio/pipeline/runner.hpp"
#include "gvio/pipeline/system_config.hpp"

namespace gvio::cli {

// Opens the dataset at `path`: an EuRoC/TUM-VI ASL folder (or mav0 itself), a 4Seasons
// recording, or a ROS 1 bag, as detected or named by cfg.format. Throws with a message
// naming what is missing.
std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetConfig& cfg);

// The preset `gvio run` picks when no --config is given: configs/sim.yaml for a dataset the
// simulator wrote, else by detected layout: tumvi.yaml, 4seasons.yaml, viode.yaml (ROS
// bags), euroc.yaml. "" if the file is not found.
std::string defaultPreset(const std::string& dataset);
// Directory holding the presets: $GVIO_CONFIG_DIR, else the source tree's configs/.
std::string configDir();
// The report page's files (report/ and node_modules/): $GVIO_WEB_DIR, else the source tree's
// web/ (docs/report.md).
std::string webDir();
// Writes DIR/report.html; its path into o->html. Libraries not installed: a warning, not an
// error; any other failure is one of o->errors.
void writeHtmlInto(const std::string& dir, RunOutputs* o);

struct RunRequest {
  std::string dataset;
  std::string preset;                  // "" = defaultPreset(dataset)
  std::vector<std::string> overrides;  // key=value
  std::string out_dir;
  std::string gt;                      // "" = the dataset's own ground truth, if any
  bool quiet = false;                  // no progress bar, no summary
  bool no_write = false;               // bench: skip trajectory/report files
  bool html = true;                    // also write report.html (gvio/report)
};

struct RunOutcome {
  RunResult result;
  RunOutputs outputs;
  std::string preset_used;
};

// Checks what can be checked before the run (the output folder is a writable folder, the
// --gt file reads, pipeline.start_frame is inside the dataset), runs, writes the outputs.
// Throws (exit 1) on those checks; errors during the run end it with partial outputs.
RunOutcome runDataset(const RunRequest& req, const std::atomic<bool>* stop);

// Prints the summary, "wrote ..." for the files that were written and one "gvio: error:" line
// per file that was not or for the error that stopped the run; returns the exit code: 1 for
// an error (in the run or writing its outputs), 130 interrupted, 3 unsuccessful, 0 success.
int reportOutcome(const RunOutcome& o, const std::string& prefix);

// SIGINT/SIGTERM set this flag (a signal handler can only reach a global); the pipeline
// polls it and stops cleanly, writing what is done marked partial.
const std::atomic<bool>* installStopHandler();

}  // namespace gvio::cli
