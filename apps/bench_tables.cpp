#include "apps/bench_tables.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "gvio/core/atomic_file.hpp"

namespace gvio::cli {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Cell {
  std::vector<double> ate;  // successful runs
  int runs = 0, failures = 0;
  int timed = 0;  // runs that finished (their timers and wall time count)
  std::map<std::string, double> timing_sum;  // mean ms per timer, summed over runs
  double ms_frame_sum = 0;  // whole-process wall ms per processed frame, summed over runs
};

// A sequence counts against a config when any run failed or the mean ATE exceeds 10 cm.
bool cellIsBad(const Cell& c) {
  if (c.failures > 0 || c.ate.empty()) return true;
  double m = 0;
  for (double a : c.ate) m += a;
  return m / c.ate.size() > 0.10;
}

std::string fmtAte(const Cell& c) {
  if (c.ate.empty()) return "X";
  double m = 0;
  for (double a : c.ate) m += a;
  m /= c.ate.size();
  char b[64];
  std::snprintf(b, sizeof(b), "%.3f%s", m, c.failures ? "*" : "");
  return b;
}

}  // namespace

std::vector<std::string> splitList(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);)
    if (!item.empty()) out.push_back(item);
  return out;
}

BenchConfig parseConfigSpec(const std::string& spec) {
  BenchConfig c;
  const auto colon = spec.find(':');
  std::string head = spec.substr(0, colon);
  if (colon != std::string::npos) c.overrides = splitList(spec.substr(colon + 1), ';');
  const auto eq = head.find('=');
  if (eq != std::string::npos) {
    c.label = head.substr(0, eq);
    c.preset = head.substr(eq + 1);
  } else if (head.size() > 5 && head.substr(head.size() - 5) == ".yaml") {
    c.label = fs::path(head).stem().string();
    c.preset = head;
  } else {
    c.label = head;
  }
  return c;
}

BenchRun missingRun(const std::string& dataset, const std::string& config, int run,
                    const std::string& state) {
  BenchRun r;
  r.dataset = dataset;
  r.config = config;
  r.run = run;
  r.ok = false;
  r.ate = NAN;
  r.state = state;
  return r;
}

json toJson(const BenchRun& r) {
  return {{"dataset", r.dataset},
          {"config", r.config},
          {"run", r.run},
          {"success", r.ok},
          {"ate_rmse_m", r.ok ? json(r.ate) : json(nullptr)},
          {"frames", r.frames_total},
          {"with_pose", r.with_pose},
          {"failures", r.failures},
          {"fps", r.fps},
          {"wall_s", r.wall_s},
          {"ms_frame", r.ms_frame},
          {"timers_mean_ms", r.timers},
          {"state", r.state},
          {"key", r.key}};
}

BenchRun benchRunFromJson(const json& j) {
  BenchRun r;
  r.dataset = j.at("dataset").get<std::string>();
  r.config = j.at("config").get<std::string>();
  r.run = j.at("run").get<int>();
  r.ok = j.at("success").get<bool>();
  r.ate = j.at("ate_rmse_m").is_number() ? j["ate_rmse_m"].get<double>() : NAN;
  r.frames_total = j.at("frames").get<long>();
  r.with_pose = j.at("with_pose").get<long>();
  r.failures = j.at("failures").get<long>();
  r.fps = j.at("fps").get<double>();
  r.wall_s = j.at("wall_s").get<double>();
  r.ms_frame = j.at("ms_frame").get<double>();
  r.timers = j.at("timers_mean_ms").get<std::map<std::string, double>>();
  r.state = j.value("state", std::string("COMPLETED"));
  r.key = j.value("key", std::string());
  return r;
}

json toJson(const BenchLayout& l) {
  json entries = json::array(), configs = json::array();
  for (const auto& e : l.entries)
    entries.push_back({{"group", e.group}, {"name", e.name}, {"label", e.label}, {"path", e.path}});
  for (const auto& c : l.configs)
    configs.push_back({{"label", c.label}, {"preset", c.preset}, {"overrides", c.overrides}});
  return {{"entries", entries}, {"configs", configs}, {"missing", l.missing}};
}

BenchLayout benchLayoutFromJson(const json& j) {
  BenchLayout l;
  for (const auto& e : j.at("entries"))
    l.entries.push_back({e.at("group").get<std::string>(), e.at("name").get<std::string>(),
                         e.at("label").get<std::string>(), e.at("path").get<std::string>()});
  for (const auto& c : j.at("configs")) {
    BenchConfig b;
    b.label = c.at("label").get<std::string>();
    b.preset = c.at("preset").get<std::string>();
    b.overrides = c.at("overrides").get<std::vector<std::string>>();
    l.configs.push_back(b);
  }
  l.missing = j.at("missing").get<std::vector<std::string>>();
  return l;
}

void writeRunRecord(const std::string& run_dir, const BenchRun& r) {
  fs::create_directories(run_dir);
  writeFileAtomic((fs::path(run_dir) / "record.json").string(), toJson(r).dump(1) + "\n");
}

bool readRunRecord(const std::string& run_dir, BenchRun* r) {
  std::ifstream in(fs::path(run_dir) / "record.json");
  if (!in) return false;
  try {
    *r = benchRunFromJson(json::parse(in));
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string benchRunsCsv(const std::vector<BenchRun>& runs) {
  std::ostringstream raw;
  raw << "dataset,config,run,success,ate_rmse_m,frames,with_pose,failures,fps,wall_s,state\n";
  for (const auto& r : runs)
    raw << r.dataset << "," << r.config << "," << r.run << "," << r.ok << "," << r.ate << ","
        << r.frames_total << "," << r.with_pose << "," << r.failures << "," << r.fps << ","
        << r.wall_s << "," << r.state << "\n";
  return raw.str();
}

void writeBenchRunsCsv(const std::string& out_dir, const std::vector<BenchRun>& runs) {
  writeFileAtomic((fs::path(out_dir) / "runs.csv").string(), benchRunsCsv(runs));
}

void writeBenchTables(const std::string& out_dir, const BenchLayout& layout,
                      const std::vector<BenchRun>& runs) {
  const auto& entries = layout.entries;
  const auto& cfgs = layout.configs;
  std::map<std::pair<std::string, std::string>, Cell> cells;
  std::vector<const BenchRun*> no_result;
  for (const auto& r : runs) {
    Cell& cell = cells[{r.dataset, r.config}];
    ++cell.runs;
    if (r.ok) cell.ate.push_back(r.ate);
    else ++cell.failures;
    if (r.state != "COMPLETED") {
      no_result.push_back(&r);
      continue;
    }
    ++cell.timed;
    for (const auto& [name, t] : r.timers) cell.timing_sum[name] += t;
    cell.ms_frame_sum += r.ms_frame;
  }
  // Table I: ATE RMSE (m) per sequence, mean over runs; X = every run failed, * = some.
  std::ostringstream md, csv;
  md << "| config |";
  csv << "config";
  for (const auto& e : entries) {
    md << " " << e.label << " |";
    csv << "," << e.label;
  }
  md << " mean | success | > 10 cm |\n|---|";
  csv << ",mean,success_rate,over_10cm\n";
  for (size_t i = 0; i < entries.size() + 3; ++i) md << "---|";
  md << "\n";
  for (const auto& c : cfgs) {
    md << "| " << c.label << " |";
    csv << c.label;
    double sum = 0;
    int n = 0, ok_runs = 0, all_runs = 0, bad = 0;
    for (const auto& e : entries) {
      const Cell& cell = cells[{e.label, c.label}];
      md << " " << fmtAte(cell) << " |";
      csv << "," << fmtAte(cell);
      for (double a : cell.ate) sum += a, ++n;
      ok_runs += cell.runs - cell.failures;
      all_runs += cell.runs;
      if (cellIsBad(cell)) ++bad;
    }
    char b[96];
    std::snprintf(b, sizeof(b), " %s | %d/%d | %d |",
                  n ? std::to_string(sum / n).substr(0, 6).c_str() : "X", ok_runs, all_runs, bad);
    md << b << "\n";
    csv << "," << (n ? std::to_string(sum / n) : "X") << ","
        << (all_runs ? double(ok_runs) / all_runs : 0) << "," << bad << "\n";
  }
  // Table I: the same cells grouped by dataset, each group followed by its mean and success
  // rate, as in the paper's unified table.
  std::vector<std::string> groups;
  for (const auto& e : entries)
    if (std::find(groups.begin(), groups.end(), e.group) == groups.end()) groups.push_back(e.group);
  std::ostringstream t1, t2;
  t1 << "| |";
  for (const auto& g : groups) {
    for (const auto& e : entries)
      if (e.group == g) t1 << " " << (g.empty() ? "other" : g) << " |";
    t1 << " " << (g.empty() ? "other" : g) << " mean | SR |";
  }
  t1 << "\n| config |";
  for (const auto& g : groups) {
    for (const auto& e : entries)
      if (e.group == g) t1 << " " << e.label << " |";
    t1 << " | |";
  }
  t1 << "\n|---|";
  for (const auto& g : groups) {
    for (const auto& e : entries)
      if (e.group == g) t1 << "---|";
    t1 << "---|---|";
  }
  t1 << "\n";
  t2 << "| config |";
  for (const auto& g : groups) t2 << " " << (g.empty() ? "other" : g) << " ATE (SR) |";
  t2 << "\n|---|";
  for (size_t i = 0; i < groups.size(); ++i) t2 << "---|";
  t2 << "\n";
  for (const auto& c : cfgs) {
    t1 << "| " << c.label << " |";
    t2 << "| " << c.label << " |";
    for (const auto& g : groups) {
      double sum = 0;
      int n = 0, ok_runs = 0, all_runs = 0;
      for (const auto& e : entries) {
        if (e.group != g) continue;
        const Cell& cell = cells[{e.label, c.label}];
        t1 << " " << fmtAte(cell) << " |";
        if (!cell.ate.empty()) {
          double m = 0;
          for (double a : cell.ate) m += a;
          sum += m / cell.ate.size();
          ++n;
        }
        ok_runs += cell.runs - cell.failures;
        all_runs += cell.runs;
      }
      char b[96];
      std::snprintf(b, sizeof(b), " %s | %.0f%% |",
                    n ? std::to_string(sum / n).substr(0, 6).c_str() : "X",
                    all_runs ? 100.0 * ok_runs / all_runs : 0.0);
      t1 << b;
      std::snprintf(b, sizeof(b), " %s (%.0f%%) |",
                    n ? std::to_string(sum / n).substr(0, 6).c_str() : "X",
                    all_runs ? 100.0 * ok_runs / all_runs : 0.0);
      t2 << b;
    }
    t1 << "\n";
    t2 << "\n";
  }
  const std::string legend =
      "\nATE RMSE in metres after SE(3) alignment, mean over successful runs; "
      "X: every run failed; *: some runs failed (success = poses for >= 90% of frames). "
      "Group means are over the sequences with a successful run; SR = successful runs / runs; "
      "> 10 cm (table.md): sequences with a failed run or a mean ATE above 0.10 m.\n";
  std::string not_found;
  for (const auto& m : layout.missing) not_found += (not_found.empty() ? "" : ", ") + m;
  // Runs whose task never finished (a Slurm task cancelled, timed out or killed; a local
  // bench interrupted): failures in the cells above, named here with the reason.
  std::string unfinished;
  for (const BenchRun* r : no_result)
    unfinished += std::string(unfinished.empty() ? "" : ", ") + r->dataset + " / " + r->config +
                  " / run " + std::to_string(r->run) + ": " + r->state;
  if (!unfinished.empty()) unfinished = "No result (counted as failures): " + unfinished + "\n";
  md << legend << unfinished;
  t1 << legend << (not_found.empty() ? "" : "Not found (not run): " + not_found + "\n") << unfinished;
  t2 << legend << (not_found.empty() ? "" : "Not found (not run): " + not_found + "\n") << unfinished;
  // Table IV: per-module timing (mean ms per call, averaged over the finished runs).
  std::ostringstream tmd;
  tmd << "| timer |";
  for (const auto& c : cfgs) tmd << " " << c.label << " |";
  tmd << "\n|---|";
  for (size_t i = 0; i < cfgs.size(); ++i) tmd << "---|";
  tmd << "\n";
  std::map<std::string, std::map<std::string, std::pair<double, int>>> rows;
  for (const auto& [key, cell] : cells)
    for (const auto& [name, sum] : cell.timing_sum) {
      auto& v = rows[name][key.second];
      v.first += sum;
      v.second += cell.timed;
    }
  tmd << "| whole process (wall ms a frame) |";
  for (const auto& c : cfgs) {
    double sum = 0;
    int n = 0;
    for (const auto& [key, cell] : cells)
      if (key.second == c.label) sum += cell.ms_frame_sum, n += cell.timed;
    char b[32];
    std::snprintf(b, sizeof(b), n ? " %.2f |" : " - |", n ? sum / n : 0.0);
    tmd << b;
  }
  tmd << "\n";
  for (const auto& [name, per_cfg] : rows) {
    tmd << "| " << name << " |";
    for (const auto& c : cfgs) {
      auto it = per_cfg.find(c.label);
      char b[32];
      if (it == per_cfg.end() || it->second.second == 0) std::snprintf(b, sizeof(b), " - |");
      else std::snprintf(b, sizeof(b), " %.2f |", it->second.first / it->second.second);
      tmd << b;
    }
    tmd << "\n";
  }
  fs::create_directories(out_dir);
  for (const auto& [name, text] :
       {std::pair<const char*, const std::ostringstream*>{"table.md", &md},
        {"table.csv", &csv},
        {"table1.md", &t1},
        {"table2.md", &t2},
        {"timing.md", &tmd}})
    writeFileAtomic((fs::path(out_dir) / name).string(), text->str());
  writeBenchRunsCsv(out_dir, runs);
}

}  // namespace gvio::cli
