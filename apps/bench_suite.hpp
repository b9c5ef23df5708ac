#pragma once
// Named benchmark suites (`gvio bench --suite hard`): a fixed list of simulated sequences,
// each given as the `gvio sim` arguments that make it (fixed seeds), split into a tuning half
// and a held-out half, plus the configuration rows to run on them. A suite is a YAML file
// (configs/suites/<name>.yaml, or any path); the format is in docs/pipeline.md.
#include <string>
#include <vector>

namespace gvio::cli {

struct SuiteSequence {
  std::string name;      // column label, also the cache folder's name
  std::string half;      // "tune" | "test"
  std::string sim_args;  // `gvio sim` arguments without --out; {shared} is substituted
};

struct Suite {
  std::string name;
  std::string description;
  std::vector<std::string> configs;  // bench config specs (see parseConfigSpec)
  std::vector<SuiteSequence> sequences;
};

// `spec` is a suite name (looked up as <config dir>/suites/<spec>.yaml) or a path to a YAML
// file. Throws std::runtime_error naming the file and the field on a malformed suite: a
// missing or duplicate name, a half other than tune/test, empty sim arguments, an --out in
// them.
Suite loadSuite(const std::string& spec, const std::string& config_dir);

// The folder `{shared}` stands for: $GVIO_SHARED_DIR, else <config dir>/../../shared (the
// shared/ folder beside the source tree).
std::string suiteSharedDir(const std::string& config_dir);

// The sim arguments with {shared} replaced.
std::string resolveSimArgs(const SuiteSequence& s, const std::string& shared_dir);

// Keeps only the sequences of `half` ("all", "tune", "test") and, when `only` is not empty,
// those named in it. Throws std::runtime_error for an unknown half or a name in `only` that
// the suite does not hold.
std::vector<SuiteSequence> selectSequences(const Suite& suite, const std::string& half,
                                           const std::vector<std::string>& only);

// The dataset folder of `s` under `cache_dir` (cache_dir/<name>), made or not.
std::string suiteSequenceDir(const SuiteSequence& s, const std::string& cache_dir);
// Whether a complete copy of `s` made by the same arguments is in `cache_dir`.
bool suiteSequenceReady(const SuiteSequence& s, const std::string& cache_dir,
                        const std::string& shared_dir);

// Returns the dataset folder of `s` under `cache_dir`, simulating it first (in this process,
// through the same `gvio sim` command line) unless a complete copy made by the same
// arguments is there. A copy is complete when its CSV indexes and its stamp file
// (suite_args.txt, written last, holding the resolved arguments) exist; any other content is
// replaced.
std::string ensureSuiteSequence(const SuiteSequence& s, const std::string& cache_dir,
                                const std::string& shared_dir);

}  // namespace gvio::cli
