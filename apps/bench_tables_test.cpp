#include "apps/bench_tables.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace gvio::cli {
namespace {
namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("gvio_tables_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

BenchRun run(const std::string& ds, const std::string& cfg, int r, double ate, double fe_ms) {
  BenchRun b;
  b.dataset = ds;
  b.config = cfg;
  b.run = r;
  b.ok = std::isfinite(ate);
  b.ate = ate;
  b.frames_total = 300;
  b.with_pose = b.ok ? 300 : 100;
  b.failures = b.ok ? 0 : 2;
  b.fps = 91.5;
  b.wall_s = 3.2786885245901637;
  b.ms_frame = 10.0 + r;
  b.timers = {{"frontend.total", fe_ms}, {"backend.total", 2 * fe_ms}};
  b.key = ds + "|" + cfg + "|run " + std::to_string(r);
  return b;
}

BenchLayout layout() {
  BenchLayout l;
  l.entries = {{"", "a", "seq-a", "/x/a"}, {"", "b", "seq-b", "/x/b"}};
  l.configs = {parseConfigSpec("default"), parseConfigSpec("s-klt:frontend.stereo.matcher=klt")};
  return l;
}

TEST(BenchTables, ConfigSpecsParse) {
  const BenchConfig a = parseConfigSpec("s-klt:frontend.stereo.matcher=klt;backend.window=8");
  EXPECT_EQ(a.label, "s-klt");
  EXPECT_EQ(a.preset, "");
  ASSERT_EQ(a.overrides.size(), 2u);
  EXPECT_EQ(a.overrides[1], "backend.window=8");
  const BenchConfig b = parseConfigSpec("configs/euroc.yaml");
  EXPECT_EQ(b.label, "euroc");
  EXPECT_EQ(b.preset, "configs/euroc.yaml");
  const BenchConfig c = parseConfigSpec("mine=p.yaml:k=v");
  EXPECT_EQ(c.label, "mine");
  EXPECT_EQ(c.preset, "p.yaml");
  ASSERT_EQ(c.overrides.size(), 1u);
}

TEST(BenchTables, RecordsRoundTripExactly) {
  const fs::path d = tempDir("record");
  const BenchRun a = run("seq-a", "default", 1, 0.012345678901234567, 3.3333333333333335);
  writeRunRecord(d.string(), a);
  BenchRun b;
  ASSERT_TRUE(readRunRecord(d.string(), &b));
  EXPECT_EQ(b.dataset, a.dataset);
  EXPECT_EQ(b.run, 1);
  EXPECT_EQ(b.ate, a.ate);  // bit-identical: the Slurm merge writes the local executor's bytes
  EXPECT_EQ(b.wall_s, a.wall_s);
  EXPECT_EQ(b.timers, a.timers);
  EXPECT_EQ(b.key, a.key);
  EXPECT_EQ(b.state, "COMPLETED");
  // A failed run has no ATE (null in JSON, NaN back).
  writeRunRecord(d.string(), run("seq-a", "default", 0, NAN, 1));
  ASSERT_TRUE(readRunRecord(d.string(), &b));
  EXPECT_FALSE(b.ok);
  EXPECT_TRUE(std::isnan(b.ate));
  // No record, or a truncated one: none.
  std::ofstream(d / "record.json") << "{\"dataset\": ";
  EXPECT_FALSE(readRunRecord(d.string(), &b));
  EXPECT_FALSE(readRunRecord((d / "nothing").string(), &b));
}

TEST(BenchTables, TablesFromRecordsEqualTablesFromRuns) {
  std::vector<BenchRun> runs = {run("seq-a", "default", 0, 0.0211, 4), run("seq-a", "s-klt", 0, 0.0302, 3),
                                run("seq-b", "default", 0, 0.0452, 5), run("seq-b", "s-klt", 0, NAN, 3)};
  const fs::path d1 = tempDir("direct"), d2 = tempDir("records");
  writeBenchTables(d1.string(), layout(), runs);
  std::vector<BenchRun> back;
  for (size_t i = 0; i < runs.size(); ++i) {
    const std::string dir = (d2 / "runs" / std::to_string(i)).string();
    writeRunRecord(dir, runs[i]);
    BenchRun b;
    ASSERT_TRUE(readRunRecord(dir, &b));
    back.push_back(b);
  }
  writeBenchTables(d2.string(), layout(), back);
  for (const char* f : {"table.md", "table.csv", "table1.md", "table2.md", "timing.md", "runs.csv"})
    EXPECT_EQ(readFile(d1 / f), readFile(d2 / f)) << f;
  const std::string md = readFile(d1 / "table.md");
  EXPECT_NE(md.find("| default | 0.021 | 0.045 | 0.0331 | 2/2 | 0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| s-klt | 0.030 | X | 0.0302 | 1/2 | 1 |"), std::string::npos) << md;
  EXPECT_EQ(md.find("No result"), std::string::npos);
}

TEST(BenchTables, ARunWithoutResultIsAFailureNamedWithItsState) {
  std::vector<BenchRun> runs = {run("seq-a", "default", 0, 0.0200, 4), run("seq-a", "default", 1, 0.0300, 8),
                                run("seq-b", "default", 0, 0.0400, 4),
                                missingRun("seq-b", "default", 1, "CANCELLED")};
  BenchLayout l = layout();
  l.configs.resize(1);
  const fs::path d = tempDir("missing");
  writeBenchTables(d.string(), l, runs);
  const std::string md = readFile(d / "table.md"), t1 = readFile(d / "table1.md");
  // seq-b: one of two runs has no result: a failure (*), counted in the success rate.
  EXPECT_NE(md.find("| default | 0.025 | 0.040* | 0.0300 | 3/4 | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("No result (counted as failures): seq-b / default / run 1: CANCELLED"),
            std::string::npos) << md;
  EXPECT_NE(t1.find("seq-b / default / run 1: CANCELLED"), std::string::npos) << t1;
  // Timers average over the runs that finished only: (4 + 8 + 4) / 3 ms.
  const std::string tm = readFile(d / "timing.md");
  EXPECT_NE(tm.find("| frontend.total | 5.33 |"), std::string::npos) << tm;
  EXPECT_NE(tm.find("| whole process (wall ms a frame) | 10.33 |"), std::string::npos) << tm;
  // runs.csv: the state is the last column; the missing run has no ATE.
  std::istringstream csv(readFile(d / "runs.csv"));
  std::string header, line, last;
  std::getline(csv, header);
  EXPECT_EQ(header, "dataset,config,run,success,ate_rmse_m,frames,with_pose,failures,fps,wall_s,state");
  while (std::getline(csv, line)) last = line;
  EXPECT_EQ(last, "seq-b,default,1,0,nan,0,0,0,0,0,CANCELLED");
}

}  // namespace
}  // namespace gvio::cli
