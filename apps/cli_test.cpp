// `gvio` as a user runs it: every bad input ends with exit code 1 and one line naming the
// file or key before any work; a run that is interrupted, fails mid-sequence or cannot write
// its outputs keeps (or leaves untouched) complete files and says what it did not write.
// The data: the first 20 frames of the V1_01 fixture, images linked, built per test in /tmp.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

namespace {
namespace fs = std::filesystem;

const std::string kGvio = GVIO_EXE;
const fs::path kV101 = fs::path(GVIO_SHARED_DIR) / "fixtures/euroc/V1_01_static95/mav0";

struct Result {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("gvio_cli_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `gvio ARGS` (a shell fragment) with stdout and stderr captured.
  Result gvio(const std::string& args, const std::string& prefix = "") const {
    const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
    const std::string cmd = prefix + kGvio + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(("bash -c '" + cmd + "'").c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  // A 20-frame EuRoC-layout copy: yaml and csv files copied, images linked.
  fs::path dataset(size_t frames = 20) const {
    const fs::path m = dir_ / "seq" / "mav0";
    std::vector<std::string> stamps;
    for (const char* cam : {"cam0", "cam1"}) {
      fs::create_directories(m / cam / "data");
      fs::copy_file(kV101 / cam / "sensor.yaml", m / cam / "sensor.yaml");
      std::ifstream in(kV101 / cam / "data.csv");
      std::ofstream out(m / cam / "data.csv");
      std::string line;
      std::getline(in, line);
      out << line << "\n";
      for (size_t k = 0; k < frames && std::getline(in, line); ++k) {
        out << line << "\n";
        const std::string file = line.substr(line.find(',') + 1);
        fs::create_symlink(kV101 / cam / "data" / file, m / cam / "data" / file);
        if (std::string(cam) == "cam0") stamps.push_back(line.substr(0, line.find(',')));
      }
    }
    for (const char* s : {"imu0", "state_groundtruth_estimate0"}) {
      fs::create_directories(m / s);
      fs::copy_file(kV101 / s / "sensor.yaml", m / s / "sensor.yaml");
      fs::copy_file(kV101 / s / "data.csv", m / s / "data.csv");
    }
    return m.parent_path();
  }
  // cam0's image of frame k (0-based) in the copy made by dataset().
  fs::path cam0Image(const fs::path& ds, size_t k) const {
    std::ifstream in(ds / "mav0/cam0/data.csv");
    std::string line;
    for (size_t i = 0; i <= k + 1; ++i) std::getline(in, line);
    return ds / "mav0/cam0/data" / line.substr(line.find(',') + 1);
  }
  std::string run(const fs::path& ds, const fs::path& out, const std::string& more = "") const {
    return "run --dataset " + ds.string() + " --out " + out.string() + " --quiet " + more;
  }

  fs::path dir_;
};

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

#define EXPECT_ONE_LINE_ERROR(r, text)                           \
  do {                                                           \
    EXPECT_EQ((r).code, 1) << (r).err;                           \
    EXPECT_NE((r).err.find(text), std::string::npos) << (r).err; \
    EXPECT_EQ(lines((r).err), 1) << (r).err;                     \
  } while (0)

TEST_F(Cli, UsageErrorsExitWithTheDocumentedCode1) {
  EXPECT_EQ(gvio("--help").code, 0);
  EXPECT_EQ(gvio("run --help").code, 0);
  EXPECT_EQ(gvio("").code, 1);  // a subcommand is required
  EXPECT_EQ(gvio("nosuch").code, 1);
  EXPECT_EQ(gvio("run --bogus 1").code, 1);
  const Result r = gvio("run --dataset " + dataset().string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  EXPECT_EQ(gvio("eval --gt x").code, 1);
  // Numeric options of the subcommands are range-checked by CLI11 (a usage error).
  const Result neg = gvio("eval --gt a --est b --max-dt -1");
  EXPECT_EQ(neg.code, 1);
  EXPECT_NE(neg.err.find("--max-dt"), std::string::npos) << neg.err;
  EXPECT_EQ(gvio("demo --duration -5").code, 1);
}

// `gvio ros` before it reaches a ROS master: its configuration (the ros.* keys beside the
// others), bad arguments as one line, exit 1; with no master it waits, saying so, until
// Ctrl-C (exit 130).
TEST_F(Cli, RosPrintsItsConfigurationAndRefusesBadArguments) {
  const Result cfg = gvio("ros --print-config --set ros.world_frame=odom");
  EXPECT_EQ(cfg.code, 0) << cfg.err;
  EXPECT_NE(cfg.out.find("world_frame: \"odom\""), std::string::npos) << cfg.out;
  EXPECT_NE(cfg.out.find("cam0_topic: \"/cam0/image_raw\""), std::string::npos) << cfg.out;
  EXPECT_ONE_LINE_ERROR(gvio("ros --print-config --set ros.path_every=-1"), "ros.path_every");
  EXPECT_ONE_LINE_ERROR(gvio("ros stray"), "unexpected argument 'stray'");
  const Result wait =
      gvio("ros", "ROS_MASTER_URI=http://127.0.0.1:9 timeout --preserve-status -s INT 2 ");
  if (wait.err.find("built without ROS") != std::string::npos) {
    EXPECT_EQ(wait.code, 1);
    return;
  }
  EXPECT_EQ(wait.code, 130) << wait.err;
  EXPECT_NE(wait.err.find("waiting for the ROS master at http://127.0.0.1:9"), std::string::npos)
      << wait.err;
}

TEST_F(Cli, OutOfRangeParametersAreRefusedNamingTheKey) {
  const fs::path ds = dataset(), out = dir_ / "out";
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, out, "--set frontend.detector.cell_px=0")),
                        "gvio: error: --set: bad value for 'frontend.detector.cell_px': 0 is out "
                        "of range (expected [4, 4096])");
  // (The other keys and values of the issue: pipeline/system_config_test, without a process
  // start each.)
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, out, "--set frontend.klt.win_px=99999999999")),
                        "'frontend.klt.win_px': 99999999999 is out of range (expected [3, 101])");
  // A preset file with a bad value names the file.
  std::ofstream(dir_ / "bad.yaml") << "frontend:\n  klt:\n    win_px: 0\n";
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, out, "--config " + (dir_ / "bad.yaml").string())),
                        (dir_ / "bad.yaml").string() + ": bad value for 'frontend.klt.win_px'");
  // --config naming a folder does not silently run on the defaults.
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, out, "--config " + dir_.string())),
                        dir_.string() + ": is a folder, not a config file");
  EXPECT_FALSE(fs::exists(out / "trajectory.txt"));
}

TEST_F(Cli, BadOutputFolderGroundTruthAndStartFrameFailBeforeTheRun) {
  const fs::path ds = dataset();
  std::ofstream(dir_ / "a_file") << "x";
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, dir_ / "a_file")),
                        (dir_ / "a_file").string() + ": --out folder names an existing file");
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, dir_ / "a_file" / "sub")),
                        (dir_ / "a_file" / "sub").string() + ": cannot create the --out folder");
  std::ofstream(dir_ / "gt.txt") << "# TUM\n1403715273.262142976 0 0 0 0 0 0 1\n1 2 3\n";
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, dir_ / "out", "--gt " + (dir_ / "gt.txt").string())),
                        (dir_ / "gt.txt").string() + ":3: expected 8 fields");
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, dir_ / "out", "--gt " + (dir_ / "none.txt").string())),
                        (dir_ / "none.txt").string() + ": --gt file not found");
  EXPECT_ONE_LINE_ERROR(gvio(run(ds, dir_ / "out", "--set pipeline.start_frame=100000")),
                        "pipeline.start_frame=100000 is past the end: ");
  // None of these ran the pipeline (each is refused in well under a second of work).
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "trajectory.txt"));
}

// A full disk, as a file-size limit (ulimit -f: EFBIG where a full disk gives ENOSPC): the
// files that fit are written, the one that does not is named on stderr, "wrote" leaves it out,
// the exit code is 1, and the complete report.json of an earlier run is still there, whole.
TEST_F(Cli, WriteErrorsAreReportedAndNeverTruncateAnEarlierFile) {
  const fs::path ds = dataset(), out = dir_ / "out";
  fs::create_directories(out);
  std::ofstream(out / "report.json") << "{\"earlier\": true}\n";
  const Result r = gvio(run(ds, out), "ulimit -f 8; ");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("gvio: error: " + (out / "report.json").string() +
                       ": write failed: File too large"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(out / "report.json"), "{\"earlier\": true}\n");
  EXPECT_FALSE(fs::exists(out / "report.json.tmp"));
  EXPECT_NE(r.out.find("wrote " + (out / "trajectory.txt").string()), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("report.json"), std::string::npos) << r.out;
}

// SIGTERM and SIGINT mid-run: exit 130 with a valid partial trajectory and report. Paced at
// the images' 20 Hz, the 95 frames take ~5 s; the signal comes 1 s into the run.
TEST_F(Cli, SigtermAndSigintWritePartialTrajectoryAndReport) {
  for (int sig : {SIGTERM, SIGINT}) {
    const fs::path out = dir_ / ("out" + std::to_string(sig));
    const std::string cmd = kGvio + " run --dataset " + kV101.parent_path().string() + " --out " +
                            out.string() + " --quiet --set pipeline.realtime=true >/dev/null 2>&1";
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    // The --out folder appears once the handler is installed and the run is about to start
    // (starting the process takes seconds on a loaded machine); then 1 s into the run.
    for (int i = 0; i < 600 && !fs::exists(out); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::this_thread::sleep_for(std::chrono::seconds(1));
    kill(pid, sig);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status)) << sig;
    EXPECT_EQ(WEXITSTATUS(status), 130) << sig;
    const std::string traj = slurp(out / "trajectory.txt");
    EXPECT_NE(traj.find("# partial: true (interrupted before the end of the dataset)"),
              std::string::npos)
        << sig;
    const nlohmann::json rep = nlohmann::json::parse(slurp(out / "report.json"));
    EXPECT_TRUE(rep["partial"].get<bool>()) << sig;
    EXPECT_LT(rep["frames"]["processed"].get<int>(), 95) << sig;
    EXPECT_EQ(rep["partial_reason"].get<std::string>(),
              "interrupted before the end of the dataset");
  }
}

// An exception mid-sequence (frame 12's image has the wrong size): the run stops there, exit
// 1 naming the image, and the poses so far are written, marked partial with the error.
TEST_F(Cli, MidRunErrorKeepsWhatWasDoneMarkedPartial) {
  const fs::path ds = dataset(), out = dir_ / "out";
  const fs::path bad = cam0Image(ds, 12);
  fs::remove(bad);
  cv::imwrite(bad.string(), cv::Mat(16, 16, CV_8UC1, cv::Scalar(128)));
  const Result r = gvio(run(ds, out));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("gvio: error: the run stopped after 12 frames: " + bad.string() +
                       ": image is 16x16 but cam0/sensor.yaml gives resolution 752x480"),
            std::string::npos)
      << r.err;
  const std::string traj = slurp(out / "trajectory.txt");
  EXPECT_NE(traj.find("# partial: true (stopped by an error: " + bad.string()), std::string::npos)
      << traj;
  const nlohmann::json rep = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_TRUE(rep["partial"].get<bool>());
  EXPECT_EQ(rep["frames"]["processed"].get<int>(), 12);
  EXPECT_NE(rep["error"].get<std::string>().find(bad.string()), std::string::npos);
}

// Undecodable images (truncated, zero bytes) lose their frame and are named on the console,
// not only in report.json.
TEST_F(Cli, UndecodableImagesAreNamedOnTheConsole) {
  const fs::path ds = dataset(), out = dir_ / "out";
  const fs::path bad = cam0Image(ds, 14), empty = cam0Image(ds, 16);
  const std::string bytes = slurp(bad);
  fs::remove(bad);
  std::ofstream(bad, std::ios::binary).write(bytes.data(), 2000);  // truncated PNG
  fs::remove(empty);
  std::ofstream{empty};  // zero bytes
  const Result r = gvio(run(ds, out));
  EXPECT_NE(
      r.err.find("gvio: warning: cam0: unreadable images, frame skipped: 2 (first: cam0/data/" +
                 bad.filename().string()),
      std::string::npos)
      << r.err;
  const nlohmann::json rep = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_EQ(rep["frames"]["total"].get<int>(), 20);
  EXPECT_FALSE(rep["partial"].get<bool>());
}

// IMU stamps in microseconds never overlap the images: no pose, and the health verdict says
// why instead of "ok".
TEST_F(Cli, ImuThatNeverOverlapsTheImagesIsNotHealthy) {
  const fs::path ds = dataset(), out = dir_ / "out";
  const fs::path imu = ds / "mav0/imu0/data.csv";
  std::ifstream in(imu);
  std::ostringstream fixed;
  std::string line;
  std::getline(in, line);
  fixed << line << "\n";
  while (std::getline(in, line))
    fixed << line.substr(0, 16) << line.substr(19) << "\n";  // ns -> us
  in.close();
  std::ofstream(imu) << fixed.str();
  const Result r = gvio(run(ds, out));
  EXPECT_EQ(r.code, 3) << r.err;
  const nlohmann::json rep = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_EQ(rep["health"]["status"].get<std::string>(), "no_poses");
  const std::string reasons = rep["health"]["reasons"].dump();
  EXPECT_NE(reasons.find("never overlap the image stamps"), std::string::npos) << reasons;
  EXPECT_NE(r.out.find("health: no_poses (IMU stamps ["), std::string::npos) << r.out;
}

// A bag with camchain.yaml beside it and no simulator README: the automatically picked
// viode.yaml must not hide the file beside the bag (the bag itself is junk here, so the run
// then fails on it; the note comes first).
TEST_F(Cli, FilesBesideABagWinOverTheAutomaticPreset) {
  fs::create_directories(dir_ / "bag");
  std::ofstream(dir_ / "bag" / "seq.bag") << "not a bag";
  fs::copy_file(fs::path(GVIO_SOURCE_DIR) / "configs/calib/viode_camchain.yaml",
                dir_ / "bag" / "camchain.yaml");
  const Result r = gvio("run --dataset " + (dir_ / "bag" / "seq.bag").string() + " --out " +
                        (dir_ / "out").string() + " --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("gvio: note: using " + (dir_ / "bag" / "camchain.yaml").string() +
                       " beside the bag (not the preset's calib/viode_camchain.yaml)"),
            std::string::npos)
      << r.err;
  // Named with --config, the preset's calibration stays.
  const Result named = gvio("run --dataset " + (dir_ / "bag" / "seq.bag").string() + " --out " +
                            (dir_ / "out").string() + " --quiet --config " + GVIO_SOURCE_DIR +
                            "/configs/viode.yaml");
  EXPECT_EQ(named.err.find("beside the bag"), std::string::npos) << named.err;
}

TEST_F(Cli, DegenerateSim3EvaluationIsAnError) {
  std::ofstream gt(dir_ / "gt.txt"), est(dir_ / "est.txt");
  for (int i = 0; i < 2000; ++i) {
    const double a = 0.005 * i;
    gt << 1.0 + 0.05 * i << " " << 3 * std::cos(a) << " " << 2 * std::sin(a) << " 0 0 0 0 1\n";
    est << 1.0 + 0.05 * i << " " << 1e-4 * ((i * 7919) % 13 - 6) << " "
        << 1e-4 * ((i * 104729) % 11 - 5) << " 0 0 0 0 1\n";
  }
  gt.close();
  est.close();
  const Result r = gvio("eval --gt " + (dir_ / "gt.txt").string() + " --est " +
                        (dir_ / "est.txt").string() + " --align sim3");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("degenerate sim3 alignment"), std::string::npos) << r.err;
  EXPECT_EQ(
      gvio("eval --gt " + (dir_ / "gt.txt").string() + " --est " + (dir_ / "est.txt").string())
          .code,
      0);
}

// gvio view: what is wrong is named in one line; without the page's libraries a run still
// writes everything else and says, in one warning, which file is missing.
TEST_F(Cli, ViewAndReportHtmlNameWhatIsMissing) {
  EXPECT_ONE_LINE_ERROR(gvio("view " + (dir_ / "nowhere").string()), "nowhere: not a folder");
  fs::create_directories(dir_ / "empty");
  EXPECT_ONE_LINE_ERROR(gvio("view " + (dir_ / "empty").string()), "not a gvio run folder");
  const fs::path ds = dataset(20);
  const Result r = gvio(run(ds, dir_ / "out"), "GVIO_WEB_DIR=" + (dir_ / "noweb").string() + " ");
  EXPECT_TRUE(r.code == 0 || r.code == 3) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "out/trajectory.txt"));
  EXPECT_TRUE(fs::exists(dir_ / "out/frames.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out/report.html"));
  EXPECT_NE(
      r.err.find("warning: report.html not written: report.html: " + (dir_ / "noweb").string()),
      std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("is missing"), std::string::npos) << r.err;
  EXPECT_ONE_LINE_ERROR(
      gvio("view " + (dir_ / "out").string(), "GVIO_WEB_DIR=" + (dir_ / "noweb").string() + " "),
      "scripts/setup.sh");
}

}  // namespace

// `gvio bench`'s executors (docs/bench.md): Slurm options without `--executor slurm`, and the
// Slurm executor where the Slurm tools are not on PATH, are refused with one line before any
// run; two configs with one label are refused (labels name the rows and the run folders).
TEST_F(Cli, BenchExecutorOptionsAreChecked) {
  const fs::path seq = dataset(20);
  const std::string base = "bench --datasets " + seq.string() + " --out " + (dir_ / "b").string();
  Result r = gvio(base + " --configs default --partition cpu");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the Slurm options need --executor slurm"), std::string::npos) << r.err;
  r = gvio(base + " --configs default --executor slurm", "PATH=/nonexistent ");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--executor slurm needs Slurm's sbatch on PATH"), std::string::npos)
      << r.err;
  r = gvio(base + " --configs a:pipeline.max_frames=5,a:pipeline.max_frames=6");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("two configs are labelled 'a'"), std::string::npos) << r.err;
  r = gvio(base + " --configs default --executor pbs");
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(fs::exists(dir_ / "b" / "runs"));
}
