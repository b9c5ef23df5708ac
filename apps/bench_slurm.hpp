#pragma once
// `gvio bench`'s executors. A bench is a plan: every (sequence, config, run) is one task with
// its own run folder (OUT/runs/<seq>__<config>__<run>/, written only by that task, ending with
// record.json), plus the suite sequences to simulate first. The local executor runs the tasks
// one after another in this process; the Slurm executor (docs/bench.md) writes the plan to
// OUT/slurm/plan.json and submits, with sbatch only:
//   - a job array simulating the suite sequences missing from the cache (when any),
//   - a job array of the tasks (array index = task index), after the simulation,
//   - a merge job, after every task (afterany), that writes the same tables from the records;
// a task with no record is a failure with its Slurm state (sacct, else scontrol).
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/bench_suite.hpp"
#include "apps/bench_tables.hpp"
#include "apps/commands.hpp"

namespace gvio::cli {

struct BenchTask {
  std::string dataset;  // column label
  std::string path;     // dataset folder
  std::string config;   // row label (BenchLayout::configs)
  int run = 0;
  std::string run_dir;  // OUT/runs/<dataset>__<config>__<run>
};

struct BenchPlan {
  BenchLayout layout;
  int runs = 1;
  std::string out_dir;  // absolute
  std::vector<BenchTask> tasks;  // dataset-major, then config, then run (the runs.csv order)
  // Suite sequences that are not in the cache yet (simulated first) and where they go.
  std::vector<SuiteSequence> generate;
  std::string suite_cache, shared_dir;
};

// The tasks of `layout` x runs, their folders under out_dir/runs.
BenchPlan makeBenchPlan(const BenchLayout& layout, int runs, const std::string& out_dir);
nlohmann::json toJson(const BenchPlan& p);
BenchPlan benchPlanFromJson(const nlohmann::json& j);
void writeBenchPlan(const BenchPlan& p, const std::string& file);
// Throws naming the file when it does not read or parse.
BenchPlan readBenchPlan(const std::string& file);

// What identifies a task's result: dataset path, preset, overrides, run. A record is reused
// (--resume) only when its key equals the task's.
std::string taskKey(const BenchPlan& p, size_t i);

// The task's record when it has a finished one made for the same task (key), else false.
bool finishedRecord(const BenchPlan& p, size_t i, BenchRun* r);

// Runs task i in this process, writing its run folder and then its record.json. Returns
// false (and writes no record) when `stop` ended it early.
bool runBenchTask(const BenchPlan& p, size_t i, const std::atomic<bool>* stop, BenchRun* out);

// Every task's run in plan order: its record, or missingRun(state_of(i)) when it has none.
std::vector<BenchRun> collectBenchRuns(const BenchPlan& p,
                                       const std::function<std::string(size_t)>& state_of);

struct SlurmOptions {
  std::string partition, time, mem;  // sbatch --partition, --time, --mem ("" = cluster default)
  int cpus_per_task = 0;             // sbatch --cpus-per-task (0 = cluster default)
  int max_parallel = 0;              // array throttle (--array=...%N; 0 = none)
  std::vector<std::string> sbatch_args;  // passed to every sbatch as they are
  bool wait = true;                      // false: print the job ids and return
  double poll_s = 5;                     // seconds between squeue polls while waiting
};

// Reads partition, time, cpus_per_task, mem, max_parallel, sbatch_args and poll_s from a
// YAML file into `so` (keys that are absent keep their value). Throws naming file and key.
void readSlurmConfig(const std::string& file, SlurmOptions* so);

// Submits the plan (with `resume`, only the tasks without a finished record) and, unless
// so.wait is false, waits for the merge, printing progress. Returns the exit code: 0 every
// run has a result, 3 some have none (named in the tables), 1 the merge did not run, 130
// interrupted while waiting (the jobs go on).
int runBenchSlurm(const BenchPlan& plan, const SlurmOptions& so, bool resume,
                  const std::atomic<bool>* stop);

// The bench's outputs, for both executors: the tables and runs.csv from `runs` (said on
// stdout) and report.html (web libraries missing: a warning only).
void writeBenchOutputs(const std::string& out_dir, const BenchLayout& layout,
                       const std::vector<BenchRun>& runs);
// Prints OUT/table1.md.
void printBenchTable1(const std::string& out_dir);

// The hidden subcommands the Slurm jobs run: `gvio bench-task --plan FILE (--task N |
// --generate N)` and `gvio bench-merge --plan FILE`.
void addBenchJobs(CLI::App& app, ExitCode* rc);

}  // namespace gvio::cli
