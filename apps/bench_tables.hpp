#pragma once
// `gvio bench`'s results as records and tables. Every (dataset, config, run) leaves a
// BenchRun (record.json in its run folder); the tables (table.md, table.csv, table1.md,
// table2.md, timing.md) and runs.csv are written from the records alone, so the local and the
// Slurm executor (apps/bench_slurm.hpp) write the same bytes for the same runs.
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gvio/io/dataset_catalog.hpp"

namespace gvio::cli {

struct BenchConfig {
  std::string label;
  std::string preset;                  // "" = the dataset's default preset
  std::vector<std::string> overrides;  // key=value, --set ones included
};

// The non-empty items of `s` split at `sep`, untrimmed (config specs, dataset lists).
std::vector<std::string> splitList(const std::string& s, char sep);

// "default" | "path/to/preset.yaml" | "label:key=value;key=value" | "label=preset.yaml:k=v"
BenchConfig parseConfigSpec(const std::string& spec);

// What the tables are made of: the sequences (columns, grouped), the configs (rows), the
// dataset names that were not found (noted under the tables).
struct BenchLayout {
  std::vector<CatalogEntry> entries;
  std::vector<BenchConfig> configs;
  std::vector<std::string> missing;
};

// One run. state: "COMPLETED" for a run that finished (successful or not), else why there is
// no result: the Slurm state of its task (CANCELLED, TIMEOUT, FAILED, OUT_OF_MEMORY, ...) or
// "MISSING".
struct BenchRun {
  std::string dataset, config;  // labels
  int run = 0;
  bool ok = false;
  double ate = 0;  // ATE RMSE (m); NaN unless ok
  long frames_total = 0, with_pose = 0, failures = 0;
  double fps = 0, wall_s = 0;
  double ms_frame = 0;                  // whole-process wall ms per processed frame (0: none)
  std::map<std::string, double> timers;  // mean ms per call, per timer
  std::string state = "COMPLETED";
  std::string key;  // what the run was (dataset path, preset, overrides, run): --resume checks it
};

// A run with no result (its task never finished): a failure with that state.
BenchRun missingRun(const std::string& dataset, const std::string& config, int run,
                    const std::string& state);

nlohmann::json toJson(const BenchRun& r);
BenchRun benchRunFromJson(const nlohmann::json& j);
nlohmann::json toJson(const BenchLayout& l);
BenchLayout benchLayoutFromJson(const nlohmann::json& j);

// DIR/record.json, written atomically (a task's last write: its presence means done).
void writeRunRecord(const std::string& run_dir, const BenchRun& r);
// Reads DIR/record.json; false when there is none (or it does not parse).
bool readRunRecord(const std::string& run_dir, BenchRun* r);

// runs.csv: one row per run, in the order given; `state` is the last column.
std::string benchRunsCsv(const std::vector<BenchRun>& runs);
void writeBenchRunsCsv(const std::string& out_dir, const std::vector<BenchRun>& runs);

// table.md, table.csv, table1.md, table2.md, timing.md and runs.csv in out_dir.
void writeBenchTables(const std::string& out_dir, const BenchLayout& layout,
                      const std::vector<BenchRun>& runs);

}  // namespace gvio::cli
