#include "apps/bench_suite.hpp"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "apps/commands.hpp"

namespace gvio::cli {
namespace fs = std::filesystem;

namespace {

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return "";
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string scalar(const YAML::Node& n, const std::string& key, const std::string& where) {
  const YAML::Node v = n[key];
  if (!v || !v.IsScalar() || v.as<std::string>().empty())
    throw std::runtime_error(where + ": '" + key + "' is missing or not a non-empty string");
  return v.as<std::string>();
}

SuiteSequence parseSequence(const YAML::Node& n, const std::string& where) {
  if (!n.IsMap()) throw std::runtime_error(where + ": a sequence must be a map {name, half, sim}");
  SuiteSequence s;
  s.name = scalar(n, "name", where);
  s.half = scalar(n, "half", where + " (" + s.name + ")");
  s.sim_args = scalar(n, "sim", where + " (" + s.name + ")");
  if (s.half != "tune" && s.half != "test")
    throw std::runtime_error(where + " (" + s.name + "): half must be 'tune' or 'test', not '" +
                             s.half + "'");
  if (s.name.find_first_of("/ \\") != std::string::npos)
    throw std::runtime_error(where + ": sequence name '" + s.name + "' holds '/', '\\' or a space");
  if (s.sim_args.find("--out") != std::string::npos)
    throw std::runtime_error(where + " (" + s.name + "): sim must not name --out (the cache does)");
  return s;
}

}  // namespace

Suite loadSuite(const std::string& spec, const std::string& config_dir) {
  fs::path path = spec;
  if (!fs::is_regular_file(path)) path = fs::path(config_dir) / "suites" / (spec + ".yaml");
  if (!fs::is_regular_file(path))
    throw std::runtime_error("--suite " + spec + ": neither a file nor a suite under " +
                             (fs::path(config_dir) / "suites").string());
  const std::string file = path.string();
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file + ": " + e.what());
  }
  Suite suite;
  suite.name = scalar(root, "name", file);
  if (root["description"]) suite.description = root["description"].as<std::string>();
  const YAML::Node configs = root["configs"];
  if (configs && !configs.IsSequence()) throw std::runtime_error(file + ": 'configs' must be a list");
  if (configs)
    for (const auto& c : configs) suite.configs.push_back(c.as<std::string>());
  const YAML::Node seqs = root["sequences"];
  if (!seqs || !seqs.IsSequence() || seqs.size() == 0)
    throw std::runtime_error(file + ": 'sequences' must be a non-empty list");
  std::set<std::string> names;
  for (size_t i = 0; i < seqs.size(); ++i) {
    SuiteSequence s = parseSequence(seqs[i], file + ": sequences[" + std::to_string(i) + "]");
    if (!names.insert(s.name).second)
      throw std::runtime_error(file + ": sequence name '" + s.name + "' appears twice");
    suite.sequences.push_back(s);
  }
  return suite;
}

std::string suiteSharedDir(const std::string& config_dir) {
  if (const char* env = std::getenv("GVIO_SHARED_DIR")) return env;
  return fs::weakly_canonical(fs::path(config_dir) / ".." / ".." / "shared").string();
}

std::string resolveSimArgs(const SuiteSequence& s, const std::string& shared_dir) {
  std::string a = s.sim_args;
  const std::string key = "{shared}";
  for (size_t at; (at = a.find(key)) != std::string::npos;) a.replace(at, key.size(), shared_dir);
  return a;
}

std::vector<SuiteSequence> selectSequences(const Suite& suite, const std::string& half,
                                           const std::vector<std::string>& only) {
  if (half != "all" && half != "tune" && half != "test")
    throw std::runtime_error("--half must be all, tune or test, not '" + half + "'");
  for (const auto& name : only) {
    bool known = false;
    for (const auto& s : suite.sequences) known = known || s.name == name;
    if (!known) throw std::runtime_error("--only " + name + ": suite '" + suite.name + "' has no such sequence");
  }
  std::vector<SuiteSequence> out;
  for (const auto& s : suite.sequences) {
    if (half != "all" && s.half != half) continue;
    bool named = only.empty();
    for (const auto& name : only) named = named || s.name == name;
    if (named) out.push_back(s);
  }
  return out;
}

std::string suiteSequenceDir(const SuiteSequence& s, const std::string& cache_dir) {
  return (fs::path(cache_dir) / s.name).string();
}

bool suiteSequenceReady(const SuiteSequence& s, const std::string& cache_dir,
                        const std::string& shared_dir) {
  const fs::path dir = suiteSequenceDir(s, cache_dir);
  return fs::exists(dir / "mav0/cam1/data.csv") &&
         fs::exists(dir / "mav0/state_groundtruth_estimate0/data.csv") &&
         readText(dir / "suite_args.txt") == resolveSimArgs(s, shared_dir) + "\n";
}

std::string ensureSuiteSequence(const SuiteSequence& s, const std::string& cache_dir,
                                const std::string& shared_dir) {
  const fs::path dir = suiteSequenceDir(s, cache_dir);
  const fs::path stamp = dir / "suite_args.txt";
  const std::string args = resolveSimArgs(s, shared_dir);
  if (suiteSequenceReady(s, cache_dir, shared_dir)) return dir.string();
  if (fs::exists(dir)) fs::remove_all(dir);
  std::fprintf(stderr, "bench: simulating %s: gvio sim --out %s %s\n", s.name.c_str(),
               dir.string().c_str(), args.c_str());
  CLI::App app;
  app.require_subcommand(1);
  ExitCode rc;
  addSim(app, &rc);
  try {
    app.parse("sim --out \"" + dir.string() + "\" " + args, false);
  } catch (const CLI::ParseError& e) {
    throw std::runtime_error("suite sequence " + s.name + ": bad sim arguments '" + args +
                             "': " + e.what());
  }
  if (rc.value != 0) throw std::runtime_error("suite sequence " + s.name + ": gvio sim failed");
  std::ofstream(stamp) << args << "\n";
  return dir.string();
}

}  // namespace gvio::cli
