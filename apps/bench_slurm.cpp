#include "apps/bench_slurm.hpp"

#include <sys/wait.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "apps/run_common.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/report/html_report.hpp"

namespace gvio::cli {
namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------------------------------
// The plan
// ---------------------------------------------------------------------------------------

BenchPlan makeBenchPlan(const BenchLayout& layout, int runs, const std::string& out_dir) {
  BenchPlan p;
  p.layout = layout;
  p.runs = runs;
  p.out_dir = fs::absolute(out_dir).lexically_normal().string();
  for (const auto& e : layout.entries)
    for (const auto& c : layout.configs)
      for (int r = 0; r < runs; ++r)
        p.tasks.push_back(
            {e.label, e.path, c.label, r,
             (fs::path(p.out_dir) / "runs" / (e.label + "__" + c.label + "__" + std::to_string(r)))
                 .string()});
  return p;
}

json toJson(const BenchPlan& p) {
  json tasks = json::array(), gen = json::array();
  for (const auto& t : p.tasks)
    tasks.push_back({{"dataset", t.dataset},
                     {"path", t.path},
                     {"config", t.config},
                     {"run", t.run},
                     {"run_dir", t.run_dir}});
  for (const auto& s : p.generate)
    gen.push_back({{"name", s.name}, {"half", s.half}, {"sim", s.sim_args}});
  return {{"layout", toJson(p.layout)}, {"runs", p.runs},         {"out_dir", p.out_dir},
          {"tasks", tasks},             {"generate", gen},        {"suite_cache", p.suite_cache},
          {"shared_dir", p.shared_dir}};
}

BenchPlan benchPlanFromJson(const json& j) {
  BenchPlan p;
  p.layout = benchLayoutFromJson(j.at("layout"));
  p.runs = j.at("runs").get<int>();
  p.out_dir = j.at("out_dir").get<std::string>();
  for (const auto& t : j.at("tasks"))
    p.tasks.push_back({t.at("dataset").get<std::string>(), t.at("path").get<std::string>(),
                       t.at("config").get<std::string>(), t.at("run").get<int>(),
                       t.at("run_dir").get<std::string>()});
  for (const auto& s : j.at("generate"))
    p.generate.push_back({s.at("name").get<std::string>(), s.at("half").get<std::string>(),
                          s.at("sim").get<std::string>()});
  p.suite_cache = j.at("suite_cache").get<std::string>();
  p.shared_dir = j.at("shared_dir").get<std::string>();
  return p;
}

void writeBenchPlan(const BenchPlan& p, const std::string& file) {
  writeFileAtomic(file, toJson(p).dump(1) + "\n");
}

BenchPlan readBenchPlan(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot read the bench plan");
  try {
    return benchPlanFromJson(json::parse(in));
  } catch (const std::exception& e) {
    throw std::runtime_error(file + ": not a gvio bench plan: " + e.what());
  }
}

namespace {
const BenchConfig& configOf(const BenchPlan& p, const std::string& label) {
  for (const auto& c : p.layout.configs)
    if (c.label == label) return c;
  throw std::runtime_error("bench plan: no config '" + label + "'");
}
}  // namespace

std::string taskKey(const BenchPlan& p, size_t i) {
  const BenchTask& t = p.tasks.at(i);
  const BenchConfig& c = configOf(p, t.config);
  std::string k = t.path + "|" + c.preset;
  for (const auto& o : c.overrides) k += "|" + o;
  return k + "|run " + std::to_string(t.run);
}

bool finishedRecord(const BenchPlan& p, size_t i, BenchRun* r) {
  BenchRun rec;
  if (!readRunRecord(p.tasks.at(i).run_dir, &rec)) return false;
  if (rec.state != "COMPLETED" || rec.key != taskKey(p, i)) return false;
  *r = rec;
  return true;
}

bool runBenchTask(const BenchPlan& p, size_t i, const std::atomic<bool>* stop, BenchRun* out) {
  const BenchTask& t = p.tasks.at(i);
  const BenchConfig& c = configOf(p, t.config);
  fs::remove(fs::path(t.run_dir) / "record.json");
  RunRequest req;
  req.dataset = t.path;
  req.preset = c.preset;
  req.overrides = c.overrides;
  req.overrides.push_back("pipeline.progress=false");
  req.html = false;  // one report.html for the bench; `gvio view` makes a run's
  req.out_dir = t.run_dir;
  std::fprintf(stderr, "bench: %s / %s / run %d\n", t.dataset.c_str(), t.config.c_str(), t.run);
  const RunOutcome o = runDataset(req, stop);
  if (stop->load()) return false;
  BenchRun r;
  r.dataset = t.dataset;
  r.config = t.config;
  r.run = t.run;
  r.ok = o.result.success && o.outputs.ate.has_value();
  r.ate = r.ok ? o.outputs.ate->trans_m.rmse : NAN;
  r.frames_total = long(o.result.frames_total);
  r.with_pose = long(o.result.frames_with_pose);
  r.failures = o.result.failures;
  r.wall_s = o.result.wall_s;
  r.fps = o.result.wall_s > 0 ? o.result.frames_processed / o.result.wall_s : 0;
  r.ms_frame = o.result.frames_processed > 0 ? 1e3 * o.result.wall_s / o.result.frames_processed : 0;
  for (const auto& [name, tm] : o.result.timers.snapshot()) r.timers[name] = tm.mean_ms;
  r.key = taskKey(p, i);
  writeRunRecord(t.run_dir, r);
  *out = r;
  return true;
}

std::vector<BenchRun> collectBenchRuns(const BenchPlan& p,
                                       const std::function<std::string(size_t)>& state_of) {
  std::vector<BenchRun> runs;
  for (size_t i = 0; i < p.tasks.size(); ++i) {
    BenchRun r;
    if (finishedRecord(p, i, &r)) runs.push_back(r);
    else runs.push_back(missingRun(p.tasks[i].dataset, p.tasks[i].config, p.tasks[i].run, state_of(i)));
  }
  return runs;
}

// ---------------------------------------------------------------------------------------
// Slurm's command-line tools
// ---------------------------------------------------------------------------------------
namespace {

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

struct CmdResult {
  int rc = -1;
  std::string out;  // stdout and stderr
};

CmdResult runCmd(const std::vector<std::string>& argv) {
  std::string line;
  for (const auto& a : argv) line += (line.empty() ? "" : " ") + shellQuote(a);
  line += " 2>&1";
  CmdResult r;
  FILE* f = popen(line.c_str(), "r");
  if (!f) return r;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof(buf), f)) > 0;) r.out.append(buf, n);
  const int st = pclose(f);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

bool haveCommand(const std::string& name) {
  return runCmd({"sh", "-c", "command -v " + name}).rc == 0;
}

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t b = 0;
  while (b < s.size() && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  return s.substr(b);
}

// "0-3,5,7-8" from sorted indices.
std::string arraySpec(const std::vector<size_t>& idx) {
  std::string s;
  for (size_t i = 0; i < idx.size();) {
    size_t j = i;
    while (j + 1 < idx.size() && idx[j + 1] == idx[j] + 1) ++j;
    s += (s.empty() ? "" : ",") + std::to_string(idx[i]);
    if (j > i) s += "-" + std::to_string(idx[j]);
    i = j + 1;
  }
  return s;
}

// Expands "3", "2-5", "1,4-6", "[2-5]", "0-7%2" into indices.
std::vector<long> expandIndices(std::string s) {
  std::vector<long> out;
  if (auto pct = s.find('%'); pct != std::string::npos) s = s.substr(0, pct);
  std::string clean;
  for (char ch : s)
    if (ch != '[' && ch != ']') clean += ch;
  std::stringstream ss(clean);
  for (std::string part; std::getline(ss, part, ',');) {
    if (part.empty()) continue;
    const auto dash = part.find('-');
    try {
      if (dash == std::string::npos) {
        out.push_back(std::stol(part));
      } else {
        const long a = std::stol(part.substr(0, dash)), b = std::stol(part.substr(dash + 1));
        for (long k = a; k <= b && out.size() < 1000000; ++k) out.push_back(k);
      }
    } catch (const std::exception&) {
    }
  }
  return out;
}

// The state of every array task of `job` that Slurm still knows: sacct where accounting is
// on, else scontrol (which knows finished jobs for MinJobAge seconds).
std::map<long, std::string> arrayStates(const std::string& job) {
  std::map<long, std::string> st;
  const CmdResult a = runCmd({"sacct", "-n", "-P", "-X", "-j", job, "-o", "JobID,State"});
  if (a.rc == 0) {
    std::stringstream ss(a.out);
    for (std::string line; std::getline(ss, line);) {
      const auto bar = line.find('|'), us = line.find('_');
      if (bar == std::string::npos || us == std::string::npos || us > bar) continue;
      std::string state = trim(line.substr(bar + 1));
      state = state.substr(0, state.find(' '));  // "CANCELLED by 0"
      for (long k : expandIndices(line.substr(us + 1, bar - us - 1))) st[k] = state;
    }
    if (!st.empty()) return st;
  }
  const CmdResult s = runCmd({"scontrol", "show", "job", "-o", job});
  if (s.rc != 0) return st;
  std::stringstream ss(s.out);
  for (std::string line; std::getline(ss, line);) {
    std::string task, state;
    std::stringstream ws(line);
    for (std::string w; ws >> w;) {
      if (w.rfind("ArrayTaskId=", 0) == 0) task = w.substr(12);
      if (w.rfind("JobState=", 0) == 0) state = w.substr(9);
    }
    if (task.empty() || state.empty()) continue;
    for (long k : expandIndices(task)) st[k] = state;
  }
  return st;
}

// squeue's view of `jobs` (comma-separated): state -> count of array tasks still queued.
std::map<std::string, int> queued(const std::string& jobs, bool* known) {
  std::map<std::string, int> n;
  const CmdResult q = runCmd({"squeue", "-h", "-r", "-j", jobs, "-o", "%T"});
  *known = q.rc == 0;
  if (q.rc != 0) return n;  // "Invalid job id": none left
  // With -j, squeue also lists jobs that ended less than MinJobAge ago: only the states of
  // jobs that are still to run or running count.
  static const std::set<std::string> ended{"COMPLETED", "CANCELLED",  "FAILED",
                                           "TIMEOUT",   "NODE_FAIL",  "PREEMPTED",
                                           "BOOT_FAIL", "DEADLINE",   "OUT_OF_MEMORY",
                                           "REVOKED",   "SPECIAL_EXIT"};
  std::stringstream ss(q.out);
  for (std::string line; std::getline(ss, line);) {
    const std::string st = trim(line);
    if (!st.empty() && !ended.count(st)) ++n[st];
  }
  return n;
}

std::string slurmDir(const BenchPlan& p) { return (fs::path(p.out_dir) / "slurm").string(); }

json readJsonFile(const fs::path& f, json fallback) {
  std::ifstream in(f);
  if (!in) return fallback;
  try {
    return json::parse(in);
  } catch (const std::exception&) {
    return fallback;
  }
}

// The submissions of this bench folder (slurm/submissions.json): [{job, kind, tasks}], the
// latest last.
json submissions(const BenchPlan& p) {
  return readJsonFile(fs::path(slurmDir(p)) / "submissions.json", json::array());
}

void writeScript(const fs::path& file, const std::string& comment, const std::string& cmd) {
  writeFileAtomic(file.string(), "#!/bin/sh\n# " + comment + "\nexec " + cmd + "\n");
  fs::permissions(file, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                            fs::perms::others_read | fs::perms::others_exec);
}

std::string sbatch(const SlurmOptions& so, const std::vector<std::string>& extra,
                   const std::string& script, bool task_resources) {
  std::vector<std::string> argv{"sbatch", "--parsable"};
  if (!so.partition.empty()) argv.push_back("--partition=" + so.partition);
  if (!so.time.empty()) argv.push_back("--time=" + so.time);
  if (task_resources && so.cpus_per_task > 0)
    argv.push_back("--cpus-per-task=" + std::to_string(so.cpus_per_task));
  if (task_resources && !so.mem.empty()) argv.push_back("--mem=" + so.mem);
  for (const auto& a : so.sbatch_args) argv.push_back(a);
  for (const auto& a : extra) argv.push_back(a);
  argv.push_back(script);
  const CmdResult r = runCmd(argv);
  const std::string out = trim(r.out);
  std::string id;
  // --parsable prints "jobid" or "jobid;cluster" (warnings may come before it).
  const std::string last = out.substr(out.find_last_of('\n') == std::string::npos ? 0 : out.find_last_of('\n') + 1);
  for (char ch : last) {
    if (!std::isdigit(static_cast<unsigned char>(ch))) break;
    id += ch;
  }
  if (r.rc != 0 || id.empty()) {
    std::string cmd;
    for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
    throw std::runtime_error("bench: sbatch failed (" + cmd + "): " + out);
  }
  return id;
}

}  // namespace

void writeBenchOutputs(const std::string& out_dir, const BenchLayout& layout,
                       const std::vector<BenchRun>& runs) {
  writeBenchTables(out_dir, layout, runs);
  std::printf("wrote %s/table1.md, table2.md, table.md, table.csv, timing.md, runs.csv\n",
              out_dir.c_str());
  HtmlReportOptions opt;
  opt.web_dir = webDir();
  try {
    std::printf("wrote %s\n", writeBenchHtmlReport(out_dir, opt).c_str());
  } catch (const MissingWebAssets& e) {
    std::fprintf(stderr, "gvio: warning: report.html not written: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gvio: error: report.html not written: %s\n", e.what());
  }
}

void printBenchTable1(const std::string& out_dir) {
  std::ifstream in(fs::path(out_dir) / "table1.md");
  std::printf("%s", std::string(std::istreambuf_iterator<char>(in), {}).c_str());
}

void readSlurmConfig(const std::string& file, SlurmOptions* so) {
  YAML::Node n;
  try {
    n = YAML::LoadFile(file);
  } catch (const std::exception& e) {
    throw std::runtime_error(file + ": " + e.what());
  }
  if (n && n["slurm"]) n = n["slurm"];
  if (!n || !n.IsMap()) throw std::runtime_error(file + ": expected a map of Slurm options");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    try {
      if (k == "partition") so->partition = kv.second.as<std::string>();
      else if (k == "time") so->time = kv.second.as<std::string>();
      else if (k == "mem") so->mem = kv.second.as<std::string>();
      else if (k == "cpus_per_task") so->cpus_per_task = kv.second.as<int>();
      else if (k == "max_parallel") so->max_parallel = kv.second.as<int>();
      else if (k == "poll_s") so->poll_s = kv.second.as<double>();
      else if (k == "sbatch_args") so->sbatch_args = kv.second.as<std::vector<std::string>>();
      else throw std::runtime_error("unknown key (partition, time, cpus_per_task, mem, "
                                    "max_parallel, sbatch_args, poll_s)");
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(file + ": " + k + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(file + ": " + k + ": " + e.what());
    }
  }
  if (so->cpus_per_task < 0) throw std::runtime_error(file + ": cpus_per_task: must be >= 0");
  if (so->max_parallel < 0) throw std::runtime_error(file + ": max_parallel: must be >= 0");
  if (!(so->poll_s > 0)) throw std::runtime_error(file + ": poll_s: must be > 0");
}

// ---------------------------------------------------------------------------------------
// Submitting and waiting
// ---------------------------------------------------------------------------------------

int runBenchSlurm(const BenchPlan& plan, const SlurmOptions& so, bool resume,
                  const std::atomic<bool>* stop) {
  for (const char* tool : {"sbatch", "squeue", "scontrol"})
    if (!haveCommand(tool))
      throw std::runtime_error(std::string("bench: --executor slurm needs Slurm's ") + tool +
                               " on PATH (Debian: apt-get install slurm-client)");
  const fs::path sdir = slurmDir(plan);
  fs::create_directories(sdir / "logs");
  const fs::path plan_file = sdir / "plan.json";
  const json subs_before = submissions(plan);
  // Jobs of an earlier submission to this folder that are still queued would write into the
  // same run folders.
  std::string earlier;
  for (const auto& s : subs_before) earlier += (earlier.empty() ? "" : ",") + s.at("job").get<std::string>();
  if (!earlier.empty()) {
    bool known = false;
    const auto q = queued(earlier, &known);
    int n = 0;
    for (const auto& [state, c] : q) n += c;
    if (known && n > 0)
      throw std::runtime_error("bench: jobs " + earlier + " of an earlier submission to " +
                               plan.out_dir + " are still queued (" + std::to_string(n) +
                               "); wait for them or scancel them first");
  }
  if (resume && fs::exists(plan_file)) {
    const BenchPlan old = readBenchPlan(plan_file.string());
    bool same = old.tasks.size() == plan.tasks.size();
    for (size_t i = 0; same && i < plan.tasks.size(); ++i)
      same = taskKey(old, i) == taskKey(plan, i) && old.tasks[i].run_dir == plan.tasks[i].run_dir;
    if (!same)
      throw std::runtime_error("bench: --resume: " + plan_file.string() +
                               " was made by other arguments (its tasks differ); give the same "
                               "arguments, or a new --out without --resume");
  }
  writeBenchPlan(plan, plan_file.string());
  fs::remove(sdir / "merged.json");
  std::vector<size_t> todo;
  for (size_t i = 0; i < plan.tasks.size(); ++i) {
    BenchRun r;
    if (resume && finishedRecord(plan, i, &r)) continue;
    fs::remove(fs::path(plan.tasks[i].run_dir) / "record.json");
    todo.push_back(i);
  }
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  const std::string q_plan = shellQuote(plan_file.string());
  json subs = subs_before;
  std::string gen_job, run_job;
  if (!plan.generate.empty() && !todo.empty()) {
    writeScript(sdir / "generate.sh", "gvio bench: simulates one suite sequence per array task",
                shellQuote(exe) + " bench-task --plan " + q_plan + " --generate \"$SLURM_ARRAY_TASK_ID\"");
    std::vector<size_t> idx;
    for (size_t g = 0; g < plan.generate.size(); ++g) idx.push_back(g);
    gen_job = sbatch(so,
                     {"--job-name=gvio-bench-sim", "--array=" + arraySpec(idx),
                      "--output=" + (sdir / "logs" / "sim_%a.out").string(),
                      "--chdir=" + plan.out_dir},
                     (sdir / "generate.sh").string(), true);
    subs.push_back({{"job", gen_job}, {"kind", "simulate"}, {"tasks", idx}});
    std::fprintf(stderr, "bench: slurm job %s simulates %zu suite sequences into %s\n",
                 gen_job.c_str(), plan.generate.size(), plan.suite_cache.c_str());
  }
  if (!todo.empty()) {
    writeScript(sdir / "task.sh", "gvio bench: one (sequence, config, run) per array task",
                shellQuote(exe) + " bench-task --plan " + q_plan + " --task \"$SLURM_ARRAY_TASK_ID\"");
    std::vector<std::string> extra{"--job-name=gvio-bench-run",
                                   "--array=" + arraySpec(todo) +
                                       (so.max_parallel > 0 ? "%" + std::to_string(so.max_parallel) : ""),
                                   "--output=" + (sdir / "logs" / "run_%a.out").string(),
                                   "--chdir=" + plan.out_dir};
    if (!gen_job.empty()) extra.push_back("--dependency=afterany:" + gen_job);
    run_job = sbatch(so, extra, (sdir / "task.sh").string(), true);
    subs.push_back({{"job", run_job}, {"kind", "run"}, {"tasks", todo}});
  }
  writeScript(sdir / "merge.sh", "gvio bench: the tables from every task's record.json",
              shellQuote(exe) + " bench-merge --plan " + q_plan);
  std::vector<std::string> mextra{"--job-name=gvio-bench-merge",
                                  "--output=" + (sdir / "logs" / "merge.out").string(),
                                  "--chdir=" + plan.out_dir};
  if (!run_job.empty()) mextra.push_back("--dependency=afterany:" + run_job);
  // The merge is a small job: the tasks' cpus/memory are not asked for it.
  const std::string merge_job = sbatch(so, mextra, (sdir / "merge.sh").string(), false);
  subs.push_back({{"job", merge_job}, {"kind", "merge"}, {"tasks", json::array()}});
  writeFileAtomic((sdir / "submissions.json").string(), subs.dump(1) + "\n");
  std::printf("bench: submitted to Slurm: %s%zu of %zu runs (job %s), merge (job %s)\n",
              gen_job.empty() ? "" : ("simulation (job " + gen_job + "), ").c_str(), todo.size(),
              plan.tasks.size(), run_job.empty() ? "-" : run_job.c_str(), merge_job.c_str());
  std::fflush(stdout);
  if (!so.wait) {
    std::printf("bench: --no-wait: the tables appear in %s when job %s ends (squeue -j %s); "
                "runs without a result are resubmitted by the same command with --resume\n",
                plan.out_dir.c_str(), merge_job.c_str(), merge_job.c_str());
    return 0;
  }
  std::string all = merge_job;
  if (!run_job.empty()) all = run_job + "," + all;
  if (!gen_job.empty()) all = gen_job + "," + all;
  std::string last;
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    bool known = false;
    const auto q = queued(all, &known);
    int left = 0;
    for (const auto& [state, c] : q) left += c;
    size_t done = 0;
    for (size_t i : todo) done += fs::exists(fs::path(plan.tasks[i].run_dir) / "record.json");
    std::string line = "bench: slurm: " + std::to_string(done) + "/" + std::to_string(todo.size()) +
                       " runs finished";
    for (const auto& [state, c] : q) line += ", " + std::to_string(c) + " " + state;
    if (line != last) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "%s (%.0f s)\n", line.c_str(), s);
      last = line;
    }
    if (left == 0) break;
    for (double w = 0; w < so.poll_s && !stop->load(); w += 0.1)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (stop->load()) {
      std::fprintf(stderr,
                   "bench: stopped waiting; the jobs go on (scancel %s stops them); the tables "
                   "appear in %s when job %s ends\n",
                   all.c_str(), plan.out_dir.c_str(), merge_job.c_str());
      return 130;
    }
  }
  const json merged = readJsonFile(sdir / "merged.json", json());
  if (!merged.is_object()) {
    std::fprintf(stderr, "gvio: error: the merge job %s ended without writing the tables; its log: %s\n",
                 merge_job.c_str(), (sdir / "logs" / "merge.out").string().c_str());
    return 1;
  }
  printBenchTable1(plan.out_dir);
  const int missing = merged.value("no_result", 0);
  if (missing > 0) {
    std::fprintf(stderr,
                 "bench: %d of %zu runs have no result (listed under the tables, state in "
                 "runs.csv); the same command with --resume resubmits them\n",
                 missing, plan.tasks.size());
    return 3;
  }
  return 0;
}

// ---------------------------------------------------------------------------------------
// What the jobs run
// ---------------------------------------------------------------------------------------

void addBenchJobs(CLI::App& app, ExitCode* rc) {
  auto* task = app.add_subcommand("bench-task", "(internal) one task of a Slurm bench");
  task->group("");  // hidden from --help
  auto plan_file = std::make_shared<std::string>();
  auto index = std::make_shared<long>(-1);
  auto gen = std::make_shared<long>(-1);
  task->add_option("--plan", *plan_file, "the bench's slurm/plan.json")->required();
  task->add_option("--task", *index, "task index (the array index)");
  task->add_option("--generate", *gen, "suite sequence to simulate (the array index)");
  task->callback([=] {
    const auto* stop = installStopHandler();
    const BenchPlan p = readBenchPlan(*plan_file);
    if (*gen >= 0) {
      if (size_t(*gen) >= p.generate.size())
        throw std::runtime_error(*plan_file + ": no suite sequence " + std::to_string(*gen));
      ensureSuiteSequence(p.generate[*gen], p.suite_cache, p.shared_dir);
      return;
    }
    if (*index < 0 || size_t(*index) >= p.tasks.size())
      throw std::runtime_error(*plan_file + ": --task " + std::to_string(*index) +
                               " is not a task (0.." + std::to_string(p.tasks.size() - 1) + ")");
    BenchRun r;
    if (!runBenchTask(p, size_t(*index), stop, &r)) {
      std::fprintf(stderr, "bench: task %ld stopped before its end: no record\n", *index);
      rc->value = 130;
    }
  });

  auto* merge = app.add_subcommand("bench-merge", "(internal) the tables of a Slurm bench");
  merge->group("");
  auto mplan = std::make_shared<std::string>();
  merge->add_option("--plan", *mplan, "the bench's slurm/plan.json")->required();
  merge->callback([=] {
    const BenchPlan p = readBenchPlan(*mplan);
    // Which submission ran each task last, and the states Slurm reports for it.
    const json subs = submissions(p);
    std::map<size_t, std::string> job_of;
    for (const auto& s : subs)
      if (s.value("kind", "") == "run")
        for (const auto& t : s.at("tasks")) job_of[t.get<size_t>()] = s.at("job").get<std::string>();
    std::map<std::string, std::map<long, std::string>> states;
    const auto state_of = [&](size_t i) -> std::string {
      auto it = job_of.find(i);
      if (it == job_of.end()) return "MISSING";
      if (!states.count(it->second)) states[it->second] = arrayStates(it->second);
      const auto& m = states[it->second];
      auto s = m.find(long(i));
      if (s == m.end()) return "MISSING";
      // A task Slurm calls COMPLETED but that left no record: its run did not finish.
      return s->second == "COMPLETED" ? "NO_RECORD" : s->second;
    };
    const std::vector<BenchRun> runs = collectBenchRuns(p, state_of);
    writeBenchOutputs(p.out_dir, p.layout, runs);
    int no_result = 0;
    for (const auto& r : runs) no_result += r.state != "COMPLETED";
    writeFileAtomic((fs::path(slurmDir(p)) / "merged.json").string(),
                    json{{"runs", runs.size()}, {"no_result", no_result}}.dump() + "\n");
  });
  (void)rc;
}

}  // namespace gvio::cli
