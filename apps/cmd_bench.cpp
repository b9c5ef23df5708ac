// gvio bench --datasets LIST [--root DIR] --configs LIST --runs N --out DIR
// Every dataset x config, N runs each: the paper's Table I layout (ATE per sequence grouped
// by dataset, failures marked, means, success rates), its Table II layout (per dataset: mean
// ATE and success rate) and a Table-IV-like timing table, as markdown and CSV. Datasets are
// paths or names the catalog knows (euroc, viode, 4seasons, tumvi, paper, MH_01_easy, cd-n,
// ...), looked up under --root.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "apps/bench_suite.hpp"
#include "apps/commands.hpp"
#include "apps/run_common.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/io/dataset_catalog.hpp"
#include "gvio/report/html_report.hpp"

namespace gvio::cli {
namespace fs = std::filesystem;

namespace {

struct BenchConfig {
  std::string label;
  std::string preset;                  // "" = the dataset's default preset
  std::vector<std::string> overrides;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);)
    if (!item.empty()) out.push_back(item);
  return out;
}

// "default" | "path/to/preset.yaml" | "label:key=value;key=value" | "label=preset.yaml:k=v"
BenchConfig parseConfigSpec(const std::string& spec) {
  BenchConfig c;
  const auto colon = spec.find(':');
  std::string head = spec.substr(0, colon);
  if (colon != std::string::npos) c.overrides = split(spec.substr(colon + 1), ';');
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

struct Cell {
  std::vector<double> ate;  // successful runs
  int runs = 0, failures = 0;
  std::map<std::string, double> timing_sum;  // mean ms per timer, summed over runs
  double fps_sum = 0;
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
std::vector<CatalogEntry> benchEntries(const std::string& datasets, const std::string& root,
                                       const SuiteOptions& so, std::vector<std::string>* cfg_specs,
                                       std::vector<std::string>* missing,
                                       const std::atomic<bool>* stop) {
  if (datasets.empty() && so.suite.empty()) throw std::runtime_error("bench: give --datasets or --suite");
  std::vector<CatalogEntry> entries;
  if (!datasets.empty()) {
    entries = resolveDatasets(split(datasets, ','), root, missing);
    for (const auto& m : *missing) std::fprintf(stderr, "bench: not found under '%s': %s\n", root.c_str(), m.c_str());
  }
  if (!so.suite.empty()) {
    const Suite suite = loadSuite(so.suite, configDir());
    if (cfg_specs->empty()) *cfg_specs = suite.configs;
    const std::string cache = so.cache.empty() ? defaultSuiteCache(suite.name) : so.cache;
    const std::string shared = suiteSharedDir(configDir());
    for (const auto& s : selectSequences(suite, so.half, so.only)) {
      if (stop->load()) break;
      entries.push_back({s.half, s.name, s.name, ensureSuiteSequence(s, cache, shared)});
    }
  }
  if (entries.empty()) throw std::runtime_error("bench: none of the datasets was found");
  return entries;
}

}  // namespace

namespace {
// report.html of the bench folder (docs/report.md); libraries missing: a warning only.
void writeBenchHtml(const std::string& dir) {
  HtmlReportOptions opt;
  opt.web_dir = webDir();
  try {
    std::printf("wrote %s\n", writeBenchHtmlReport(dir, opt).c_str());
  } catch (const MissingWebAssets& e) {
    std::fprintf(stderr, "gvio: warning: report.html not written: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gvio: error: report.html not written: %s\n", e.what());
  }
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
  cmd->callback([=] {
    const auto* stop = installStopHandler();
    std::vector<std::string> missing;
    std::vector<std::string> cfg_specs = *configs;
    const std::vector<CatalogEntry> entries =
        benchEntries(*datasets, *root, *suite_opts, &cfg_specs, &missing, stop);
    if (suite_opts->generate_only) {
      std::printf("bench: %zu suite sequences ready\n", entries.size());
      return;
    }
    if (cfg_specs.empty()) throw std::runtime_error("bench: --configs is required (or a --suite with configs)");
    fs::create_directories(*out);
    std::vector<BenchConfig> cfgs;
    for (const auto& s : cfg_specs) {
      cfgs.push_back(parseConfigSpec(s));
      for (const auto& kv : *extra) cfgs.back().overrides.push_back(kv);
    }
    std::vector<std::string> sets;
    std::map<std::string, std::string> label_of;  // path -> column label
    for (const auto& e : entries) {
      sets.push_back(e.path);
      label_of[e.path] = e.label;
    }
    std::map<std::pair<std::string, std::string>, Cell> cells;
    std::ostringstream raw;  // rewritten whole (atomically) after each run
    raw << "dataset,config,run,success,ate_rmse_m,frames,with_pose,failures,fps,wall_s\n";
    for (const auto& ds : sets) {
      const std::string ds_name = label_of[ds];
      for (const auto& c : cfgs) {
        for (int r = 0; r < *runs && !stop->load(); ++r) {
          RunRequest req;
          req.dataset = ds;
          req.preset = c.preset;
          req.overrides = c.overrides;
          req.overrides.push_back("pipeline.progress=false");
          req.html = false;  // one report.html for the bench (below); `gvio view` makes a run's
          req.out_dir = (fs::path(*out) / "runs" / (ds_name + "__" + c.label + "__" + std::to_string(r))).string();
          std::fprintf(stderr, "bench: %s / %s / run %d\n", ds_name.c_str(), c.label.c_str(), r);
          RunOutcome o = runDataset(req, stop);
          Cell& cell = cells[{ds_name, c.label}];
          ++cell.runs;
          const bool ok = o.result.success && o.outputs.ate.has_value();
          const double ate = ok ? o.outputs.ate->trans_m.rmse : NAN;
          if (ok) cell.ate.push_back(ate); else ++cell.failures;
          for (const auto& [name, t] : o.result.timers.snapshot()) cell.timing_sum[name] += t.mean_ms;
          const double fps = o.result.wall_s > 0 ? o.result.frames_processed / o.result.wall_s : 0;
          cell.fps_sum += fps;
          if (o.result.frames_processed > 0)
            cell.ms_frame_sum += 1e3 * o.result.wall_s / o.result.frames_processed;
          raw << ds_name << "," << c.label << "," << r << "," << ok << "," << ate << ","
              << o.result.frames_total << "," << o.result.frames_with_pose << ","
              << o.result.failures << "," << fps << "," << o.result.wall_s << "\n";
          writeFileAtomic((fs::path(*out) / "runs.csv").string(), raw.str());
        }
      }
    }
    // Table I: ATE RMSE (m) per sequence, mean over runs; X = every run failed, * = some.
    std::ostringstream md, csv;
    md << "| config |";
    csv << "config";
    for (const auto& ds : sets) {
      md << " " << label_of[ds] << " |";
      csv << "," << label_of[ds];
    }
    md << " mean | success | > 10 cm |\n|---|";
    csv << ",mean,success_rate,over_10cm\n";
    for (size_t i = 0; i < sets.size() + 3; ++i) md << "---|";
    md << "\n";
    for (const auto& c : cfgs) {
      md << "| " << c.label << " |";
      csv << c.label;
      double sum = 0;
      int n = 0, ok_runs = 0, all_runs = 0, bad = 0;
      for (const auto& ds : sets) {
        const Cell& cell = cells[{label_of[ds], c.label}];
        md << " " << fmtAte(cell) << " |";
        csv << "," << fmtAte(cell);
        for (double a : cell.ate) sum += a, ++n;
        ok_runs += cell.runs - cell.failures;
        all_runs += cell.runs;
        if (cellIsBad(cell)) ++bad;
      }
      char b[96];
      std::snprintf(b, sizeof(b), " %s | %d/%d | %d |", n ? std::to_string(sum / n).substr(0, 6).c_str() : "X",
                    ok_runs, all_runs, bad);
      md << b << "\n";
      csv << "," << (n ? std::to_string(sum / n) : "X") << "," << (all_runs ? double(ok_runs) / all_runs : 0)
          << "," << bad << "\n";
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
        std::snprintf(b, sizeof(b), " %s | %.0f%% |", n ? std::to_string(sum / n).substr(0, 6).c_str() : "X",
                      all_runs ? 100.0 * ok_runs / all_runs : 0.0);
        t1 << b;
        std::snprintf(b, sizeof(b), " %s (%.0f%%) |", n ? std::to_string(sum / n).substr(0, 6).c_str() : "X",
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
    for (const auto& m : missing) not_found += (not_found.empty() ? "" : ", ") + m;
    md << legend;
    t1 << legend << (not_found.empty() ? "" : "Not found (not run): " + not_found + "\n");
    t2 << legend << (not_found.empty() ? "" : "Not found (not run): " + not_found + "\n");
    // Table IV: per-module timing (mean ms per call, averaged over runs and datasets).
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
        v.second += cell.runs;
      }
    tmd << "| whole process (wall ms a frame) |";
    for (const auto& c : cfgs) {
      double sum = 0;
      int n = 0;
      for (const auto& [key, cell] : cells)
        if (key.second == c.label) sum += cell.ms_frame_sum, n += cell.runs;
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
    for (const auto& [name, text] : {std::pair<const char*, const std::ostringstream*>{"table.md", &md},
                                     {"table.csv", &csv}, {"table1.md", &t1}, {"table2.md", &t2},
                                     {"timing.md", &tmd}})
      writeFileAtomic((fs::path(*out) / name).string(), text->str());
    std::printf("wrote %s/table1.md, table2.md, table.md, table.csv, timing.md, runs.csv\n", out->c_str());
    writeBenchHtml(*out);
    std::ifstream show(fs::path(*out) / "table1.md");
    std::printf("%s", std::string(std::istreambuf_iterator<char>(show), {}).c_str());
    rc->value = stop->load() ? 130 : 0;
  });
}

}  // namespace gvio::cli
