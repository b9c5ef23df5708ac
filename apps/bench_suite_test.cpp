#include "apps/bench_suite.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "apps/commands.hpp"
#include "gvio/sim/degradations.hpp"

namespace gvio::cli {
namespace {
namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("gvio_suite_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string writeSuite(const fs::path& dir, const std::string& text) {
  const fs::path p = dir / "suite.yaml";
  std::ofstream(p) << text;
  return p.string();
}

std::string loadError(const std::string& text) {
  const fs::path d = tempDir("errors");
  try {
    loadSuite(writeSuite(d, text), GVIO_DEFAULT_CONFIG_DIR);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(BenchSuite, MalformedSuitesNameTheFileAndTheField) {
  EXPECT_NE(loadError("sequences: [{name: a, half: tune, sim: '--seed 1'}]\n").find("'name' is missing"),
            std::string::npos);
  EXPECT_NE(loadError("name: x\n").find("'sequences' must be a non-empty list"), std::string::npos);
  const std::string dup = loadError(
      "name: x\nsequences:\n - {name: a, half: tune, sim: '--seed 1'}\n - {name: a, half: test, sim: '--seed 2'}\n");
  EXPECT_NE(dup.find("'a' appears twice"), std::string::npos) << dup;
  const std::string half = loadError("name: x\nsequences: [{name: a, half: train, sim: '--seed 1'}]\n");
  EXPECT_NE(half.find("sequences[0] (a): half must be 'tune' or 'test'"), std::string::npos) << half;
  EXPECT_NE(loadError("name: x\nsequences: [{name: a, half: tune, sim: '--out /tmp/y'}]\n").find("--out"),
            std::string::npos);
  EXPECT_NE(loadError("name: x\nsequences: [{name: a, half: tune}]\n").find("'sim' is missing"),
            std::string::npos);
  EXPECT_NE(loadError("name: [\n").find("suite.yaml"), std::string::npos);
  EXPECT_THROW(loadSuite("no-such-suite", GVIO_DEFAULT_CONFIG_DIR), std::runtime_error);
}

// The shipped hard suite: >= 20 sequences in two non-empty halves, fixed distinct seeds, every
// command line accepted by `gvio sim` (its options and its degradation names) and every file
// it names present.
TEST(BenchSuite, TheHardSuiteIsWellFormed) {
  const Suite s = loadSuite("hard", GVIO_DEFAULT_CONFIG_DIR);
  EXPECT_EQ(s.name, "hard");
  ASSERT_GE(s.sequences.size(), 20u);
  EXPECT_GE(s.configs.size(), 4u);
  std::set<std::string> seeds;
  int tune = 0, test = 0;
  for (const auto& q : s.sequences) {
    (q.half == "tune" ? tune : test)++;
    const std::string args = resolveSimArgs(q, GVIO_SHARED_DIR);
    CLI::App app;
    ExitCode rc;
    addSim(app, &rc);
    CLI::App* sim = app.get_subcommand("sim");
    sim->callback([] {});  // parse only
    ASSERT_NO_THROW(app.parse("sim --out /tmp/unused " + args, false)) << q.name << ": " << args;
    const std::string degrade = sim->get_option("--degrade")->as<std::string>();
    EXPECT_NO_THROW(sim::parseDegradations(degrade)) << q.name << ": " << degrade;
    seeds.insert(sim->get_option("--seed")->as<std::string>());
    for (const char* flag : {"--trajectory", "--imu-from", "--textures"}) {
      CLI::Option* o = sim->get_option_no_throw(flag);
      if (o && o->count() > 0) {
        EXPECT_TRUE(fs::exists(o->as<std::string>())) << q.name << " " << flag;
      }
    }
  }
  EXPECT_EQ(seeds.size(), s.sequences.size()) << "every sequence has its own seed";
  EXPECT_GE(tune, 10);
  EXPECT_GE(test, 10);
}

TEST(BenchSuite, HalvesAndNamesSelect) {
  Suite s;
  s.name = "x";
  s.sequences = {{"a", "tune", "--seed 1"}, {"b", "test", "--seed 2"}, {"c", "tune", "--seed 3"}};
  EXPECT_EQ(selectSequences(s, "all", {}).size(), 3u);
  const auto tune = selectSequences(s, "tune", {});
  ASSERT_EQ(tune.size(), 2u);
  EXPECT_EQ(tune[1].name, "c");
  const auto only = selectSequences(s, "all", {"b"});
  ASSERT_EQ(only.size(), 1u);
  EXPECT_EQ(only[0].name, "b");
  EXPECT_TRUE(selectSequences(s, "test", {"a"}).empty());
  EXPECT_THROW(selectSequences(s, "train", {}), std::runtime_error);
  EXPECT_THROW(selectSequences(s, "all", {"zz"}), std::runtime_error);
}

TEST(BenchSuite, SequencesAreSimulatedOnceAndRemadeWhenTheirArgumentsChange) {
  const fs::path cache = tempDir("cache");
  SuiteSequence q{"tiny", "tune", "--seed 5 --duration 0.4 --standstill 0.2"};
  const std::string dir = ensureSuiteSequence(q, cache.string(), GVIO_SHARED_DIR);
  EXPECT_EQ(dir, (cache / "tiny").string());
  ASSERT_TRUE(fs::exists(fs::path(dir) / "mav0/cam0/data.csv"));
  std::ifstream stamp(fs::path(dir) / "suite_args.txt");
  std::string line;
  std::getline(stamp, line);
  EXPECT_EQ(line, q.sim_args);
  const fs::path marker = fs::path(dir) / "marker";
  std::ofstream(marker) << "x";
  ensureSuiteSequence(q, cache.string(), GVIO_SHARED_DIR);  // cached: the folder is kept
  EXPECT_TRUE(fs::exists(marker));
  // Other arguments, or an interrupted simulation (no stamp): the folder is made anew.
  q.sim_args = "--seed 6 --duration 0.4 --standstill 0.2";
  ensureSuiteSequence(q, cache.string(), GVIO_SHARED_DIR);
  EXPECT_FALSE(fs::exists(marker));
  std::ifstream stamp2(fs::path(dir) / "suite_args.txt");
  std::getline(stamp2, line);
  EXPECT_EQ(line, q.sim_args);
  std::ofstream(marker) << "x";
  fs::remove(fs::path(dir) / "suite_args.txt");
  ensureSuiteSequence(q, cache.string(), GVIO_SHARED_DIR);
  EXPECT_FALSE(fs::exists(marker));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "suite_args.txt"));
  // Bad arguments: one error naming the sequence.
  SuiteSequence bad{"bad", "tune", "--seed 1 --no-such-flag"};
  try {
    ensureSuiteSequence(bad, cache.string(), GVIO_SHARED_DIR);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("suite sequence bad"), std::string::npos) << e.what();
  }
  fs::remove_all(cache);
}

}  // namespace
}  // namespace gvio::cli
