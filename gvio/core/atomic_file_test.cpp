#include "gvio/core/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace gvio {
namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("gvio_atomic_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(AtomicFile, WritesAndReplacesLeavingNoTemporary) {
  const fs::path d = tempDir("ok");
  const std::string p = (d / "report.json").string();
  writeFileAtomic(p, "first\n");
  EXPECT_EQ(slurp(p), "first\n");
  writeFileAtomic(p, "second, longer\n");
  EXPECT_EQ(slurp(p), "second, longer\n");
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  {
    AtomicFile f(p);
    std::fprintf(f.get(), "never committed\n");
  }  // destroyed without commit: the old file stays, the temporary goes
  EXPECT_EQ(slurp(p), "second, longer\n");
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  fs::remove_all(d);
}

// A full disk, simulated with a file-size limit (EFBIG instead of ENOSPC; both surface at
// write/flush time): the error names the file, the previous complete file is untouched.
TEST(AtomicFile, FullDiskIsAnErrorAndKeepsTheCompleteFile) {
  const fs::path d = tempDir("full");
  const std::string p = (d / "trajectory.txt").string();
  writeFileAtomic(p, "complete\n");
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::string e = errorOf([&] { writeFileAtomic(p, std::string(100000, 'x')); });
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, SIG_DFL);
  EXPECT_EQ(e.rfind(p + ": write failed: ", 0), 0u) << e;
  EXPECT_EQ(slurp(p), "complete\n");
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  fs::remove_all(d);
}

TEST(AtomicFile, FoldersThatAreFilesOrMissingAreErrorsNamingThePath) {
  const fs::path d = tempDir("bad");
  const std::string file = (d / "plain").string();
  writeFileAtomic(file, "x");
  EXPECT_EQ(errorOf([&] { writeFileAtomic(file + "/report.json", "y"); }),
            file + "/report.json: cannot open for writing: Not a directory");
  EXPECT_EQ(errorOf([&] { writeFileAtomic(d.string(), "y"); }),
            d.string() + ": cannot write: it is a folder");
  EXPECT_EQ(errorOf([&] { ensureWritableDir(file); }),
            file + ": output folder names an existing file, not a folder");
  EXPECT_NE(errorOf([&] { ensureWritableDir(file + "/sub"); }).find(file + "/sub: cannot create"),
            std::string::npos);
  ensureWritableDir((d / "new" / "out").string());  // created
  EXPECT_TRUE(fs::is_directory(d / "new" / "out"));
  EXPECT_TRUE(fs::is_empty(d / "new" / "out"));  // the probe file is gone
  fs::remove_all(d);
}

}  // namespace
}  // namespace gvio
