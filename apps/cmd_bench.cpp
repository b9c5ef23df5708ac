// gvio bench --datasets LIST [--root DIR] --configs LIST --runs N --out DIR
// Every dataset x config, N runs each: the paper's Table I layout (ATE per sequence grouped
// by dataset, failures marked, means, success rates), its Table II layout (per dataset: mean
// ATE and success rate) and a Table-IV-like timing table, as markdown and CSV. Datasets are
// paths or names the catalog knows (euroc, viode, 4seasons, tumvi, paper, MH_01_easy, cd-n,
// ...), looked up under --root. The runs execute here (--executor local) or as a Slurm job
// array (--executor slurm, apps/bench_slurm.hpp); the tables come from the runs' records
// (apps/bench_tables.hpp) either way. docs/bench.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "apps/bench_slurm.hpp"
#include "apps/bench_suite.hpp"
#include "apps/bench_tables.hpp"
#include "apps/commands.hpp"
#include "apps/run_common.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/io/dataset_catalog.hpp"

namespace gvio::cli {
namespace fs = std::filesystem;

namespace {

struct SuiteOptions {
  std::string suite, cache, half = "all";
  std::vector<std::string> only;
  bool generate_only = false;
};

std::string defaultSuiteCache(const std::string& suite_name) {
  fs::path base;
  if (const char* env = std::getenv("GVIO_CACHE_DIR")) base = env;
  else if (const char* home = std::getenv("HOME")) base = fs::path(home) / ".cache" / "gvio";
  else base = fs::temp_directory_path() / "gvio-cache";
  return (base / ("suite-" + suite_name)).string();
}

// The sequences to run: --datasets resolved by the catalog, then the suite's sequences
// (simulated into the cache when missing; grouped by half). A suite without --configs brings
// its own rows.
// With `plan` set (the Slurm executor), missing suite sequences are not simulated here but
// listed in plan->generate, for a Slurm job to simulate.
std::vector<CatalogEntry> benchEntries(const std::string& datasets, const std::string& root,
                                       const SuiteOptions& so, std::vector<std::string>* cfg_specs,
                                       std::vector<std::string>* missing,
                                       const std::atomic<bool>* stop, BenchPlan* plan) {
  if (datasets.empty() && so.suite.empty()) throw std::runtime_error("bench: give --datasets or --suite");
  std::vector<CatalogEntry> entries;
  if (!datasets.empty()) {
    entries = resolveDatasets(splitList(datasets, ','), root, missing);
    for (const auto& m : *missing) std::fprintf(stderr, "bench: not found under '%s': %s\n", root.c_str(), m.c_str());
  }
  if (!so.suite.empty()) {
    const Suite suite = loadSuite(so.suite, configDir());
    if (cfg_specs->empty()) *cfg_specs = suite.configs;
    const std::string cache = so.cache.empty() ? defaultSuiteCache(suite.name) : so.cache;
    const std::string shared = suiteSharedDir(configDir());
    if (plan) {
      plan->suite_cache = fs::absolute(cache).lexically_normal().string();
      plan->shared_dir = shared;
    }
    for (const auto& s : selectSequences(suite, so.half, so.only)) {
      if (stop->load()) break;
      if (plan && !suiteSequenceReady(s, cache, shared)) {
        plan->generate.push_back(s);
        entries.push_back({s.half, s.name, s.name,
                           fs::absolute(suiteSequenceDir(s, cache)).lexically_normal().string()});
        continue;
      }
      entries.push_back({s.half, s.name, s.name, ensureSuiteSequence(s, cache, shared)});
    }
  }
  if (entries.empty()) throw std::runtime_error("bench: none of the datasets was found");
  return entries;
}

}  // namespace

void addBench(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand("bench", "accuracy and timing tables over datasets x configs");
  auto datasets = std::make_shared<std::string>();
  auto configs = std::make_shared<std::vector<std::string>>();
  auto runs = std::make_shared<int>(1);
  auto out = std::make_shared<std::string>();
  auto root = std::make_shared<std::string>();
  auto suite_opts = std::make_shared<SuiteOptions>();
  cmd->add_option("--datasets", *datasets,
                  "comma-separated dataset paths or names: euroc, viode, 4seasons, tumvi, paper "
                  "(= the paper's table), or single sequences (MH_01_easy/MH01, city_day/0_none/cd-n, "
                  "oldtown_<date>/ot1, room1)");
  cmd->add_option("--root", *root, "folder holding the standard downloads (for dataset names)");
  cmd->add_option("--suite", suite_opts->suite,
                  "a named suite of simulated sequences (configs/suites/<name>.yaml, e.g. 'hard') "
                  "or a suite file; generated into --cache on first use");
  cmd->add_option("--cache", suite_opts->cache,
                  "where suite sequences are kept (default $GVIO_CACHE_DIR or ~/.cache/gvio, "
                  "then suite-<name>)");
  cmd->add_option("--half", suite_opts->half, "suite half to run: all | tune | test")
      ->capture_default_str();
  cmd->add_option("--only", suite_opts->only, "run only these suite sequences (comma-separated)")
      ->delimiter(',');
  cmd->add_flag("--generate-only", suite_opts->generate_only,
                "simulate the suite's missing sequences and stop");
  cmd->add_option("--configs", *configs,
                  "comma-separated configs: 'default', a preset .yaml, or "
                  "'label:key=value;key=value' (overrides on the default preset); "
                  "default with --suite: the suite's rows")
      ->delimiter(',');
  auto extra = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--set", *extra, "key=value appended to every config (repeatable)");
  cmd->add_option("--runs", *runs, "runs per combination")->check(CLI::PositiveNumber);
  cmd->add_option("--out", *out, "output folder")->required();
  auto executor = std::make_shared<std::string>("local");
  auto resume = std::make_shared<bool>(false);
  auto slurm = std::make_shared<SlurmOptions>();
  auto slurm_cfg = std::make_shared<std::string>();
  auto no_wait = std::make_shared<bool>(false);
  cmd->add_option("--executor", *executor,
                  "local: every run here, one after another; slurm: one Slurm array task per run "
                  "(docs/bench.md)")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->capture_default_str();
  cmd->add_flag("--resume", *resume,
                "keep the runs of --out that finished with the same arguments; run (submit) only "
                "the others");
  cmd->add_option("--slurm-config", *slurm_cfg,
                  "YAML with partition, time, cpus_per_task, mem, max_parallel, sbatch_args, "
                  "poll_s (flags below override it)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--partition", slurm->partition, "slurm: sbatch --partition");
  cmd->add_option("--time", slurm->time, "slurm: time limit of each run task (sbatch --time)");
  cmd->add_option("--cpus-per-task", slurm->cpus_per_task, "slurm: sbatch --cpus-per-task")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--mem", slurm->mem, "slurm: memory of each run task (sbatch --mem)");
  cmd->add_option("--max-parallel", slurm->max_parallel,
                  "slurm: at most this many run tasks at once (--array=...%N)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--sbatch-arg", slurm->sbatch_args,
                  "slurm: an extra sbatch option for every job, as it is (repeatable), e.g. "
                  "--sbatch-arg=--account=lab");
  cmd->add_flag("--no-wait", *no_wait, "slurm: submit, print the job ids and return");
  cmd->callback([=] {
    const auto* stop = installStopHandler();
    const bool on_slurm = *executor == "slurm";
    SlurmOptions so = *slurm;
    if (!slurm_cfg->empty()) {
      SlurmOptions from_file;
      readSlurmConfig(*slurm_cfg, &from_file);
      // Flags given on the command line win over the file.
      if (cmd->count("--partition") == 0) so.partition = from_file.partition;
      if (cmd->count("--time") == 0) so.time = from_file.time;
      if (cmd->count("--cpus-per-task") == 0) so.cpus_per_task = from_file.cpus_per_task;
      if (cmd->count("--mem") == 0) so.mem = from_file.mem;
      if (cmd->count("--max-parallel") == 0) so.max_parallel = from_file.max_parallel;
      if (cmd->count("--sbatch-arg") == 0) so.sbatch_args = from_file.sbatch_args;
      so.poll_s = from_file.poll_s;
    }
    if (const char* p = std::getenv("GVIO_SLURM_POLL_S")) so.poll_s = std::max(0.1, std::atof(p));
    so.wait = !*no_wait;
    if (!on_slurm && (*no_wait || !slurm_cfg->empty() || !so.partition.empty() ||
                      !so.time.empty() || !so.mem.empty() || so.cpus_per_task || so.max_parallel ||
                      !so.sbatch_args.empty()))
      throw std::runtime_error("bench: the Slurm options need --executor slurm");
    std::vector<std::string> missing;
    std::vector<std::string> cfg_specs = *configs;
    BenchPlan gen_plan;
    const std::vector<CatalogEntry> entries = benchEntries(
        *datasets, *root, *suite_opts, &cfg_specs, &missing, stop, on_slurm ? &gen_plan : nullptr);
    if (suite_opts->generate_only) {
      if (on_slurm) throw std::runtime_error("bench: --generate-only runs here, without --executor slurm");
      std::printf("bench: %zu suite sequences ready\n", entries.size());
      return;
    }
    if (cfg_specs.empty()) throw std::runtime_error("bench: --configs is required (or a --suite with configs)");
    BenchLayout layout;
    layout.entries = entries;
    layout.missing = missing;
    for (const auto& s : cfg_specs) {
      layout.configs.push_back(parseConfigSpec(s));
      for (const auto& kv : *extra) layout.configs.back().overrides.push_back(kv);
    }
    for (size_t i = 0; i < layout.configs.size(); ++i)
      for (size_t j = 0; j < i; ++j)
        if (layout.configs[i].label == layout.configs[j].label)
          throw std::runtime_error("bench: two configs are labelled '" + layout.configs[i].label +
                                   "'; labels name the rows and the run folders");
    ensureWritableDir(*out);
    BenchPlan plan = makeBenchPlan(layout, *runs, *out);
    if (on_slurm) {
      plan.generate = gen_plan.generate;
      plan.suite_cache = gen_plan.suite_cache;
      plan.shared_dir = gen_plan.shared_dir;
      rc->value = runBenchSlurm(plan, so, *resume, stop);
      return;
    }
    std::vector<BenchRun> done;
    size_t reused = 0;
    for (size_t i = 0; i < plan.tasks.size(); ++i) {
      const BenchTask& t = plan.tasks[i];
      BenchRun r;
      if (*resume && finishedRecord(plan, i, &r)) {
        ++reused;
      } else if (stop->load() || !runBenchTask(plan, i, stop, &r)) {
        r = missingRun(t.dataset, t.config, t.run, "INTERRUPTED");
      }
      done.push_back(r);
      writeBenchRunsCsv(plan.out_dir, done);  // progress, rewritten whole after each run
    }
    if (reused) std::fprintf(stderr, "bench: --resume: %zu of %zu runs kept from %s\n", reused, plan.tasks.size(), out->c_str());
    writeBenchOutputs(*out, layout, done);
    printBenchTable1(*out);
    rc->value = stop->load() ? 130 : 0;
  });
  addBenchJobs(app, rc);
}

}  // namespace gvio::cli
