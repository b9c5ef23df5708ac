#include "gvio/sim/simulator.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/sim/imu_synth.hpp"
#include "gvio/sim/trajectory.hpp"
#include "gvio/sim/truth.hpp"

namespace gvio::sim {
namespace {
namespace fs = std::filesystem;

// Per process: ctest runs each test in its own process, several at once.
fs::path tmpDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("gvio_sim_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> frameNames(const fs::path& mav0) {
  std::vector<std::string> names;
  std::ifstream in(mav0 / "cam0" / "data.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) names.push_back(line.substr(0, line.find(',')));
  return names;
}

// A short noise-free sequence with depth truth, shared by the read-back and truth tests.
struct CleanRun {
  fs::path dir = tmpDir("clean");
  SimSummary summary;
  CleanRun() {
    SimOptions o;
    o.out_dir = dir.string();
    o.seed = 9;
    o.duration_s = 0.6;
    o.standstill_s = 0.2;
    o.motion = MotionPreset::kFast;
    o.noise_free = true;
    o.truth = true;
    summary = simulate(o);
  }
  ~CleanRun() { fs::remove_all(dir); }  // the static instance cleans up when the binary exits
};
CleanRun& cleanRun() {
  static CleanRun r;
  return r;
}

TEST(Simulate, WritesEurocLayoutThatTheEurocReaderReadsBack) {
  const CleanRun& run = cleanRun();
  EXPECT_EQ(run.summary.frames, 13);
  EXPECT_EQ(run.summary.imu_samples, 121u);
  const fs::path mav0 = run.dir / "mav0";
  EXPECT_TRUE(fs::exists(run.dir / "README.md"));
  EXPECT_TRUE(fs::exists(mav0 / "body.yaml"));
  const std::string header =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n1403715273262142976,";
  EXPECT_EQ(slurp(mav0 / "imu0" / "data.csv").substr(0, header.size()), header);
  const std::string cam_header =
      "#timestamp [ns],filename\n1403715273262142976,1403715273262142976.png\n";
  EXPECT_EQ(slurp(mav0 / "cam1" / "data.csv").substr(0, cam_header.size()), cam_header);
  EurocReader reader(run.dir.string());
  EXPECT_EQ(reader.numFrames(), 13u);
  EXPECT_TRUE(reader.warnings().empty());
  ASSERT_TRUE(reader.groundTruthPath().has_value());
  const RigCalibration truth = eurocRig();
  const RigCalibration& cal = reader.calibration();
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(cal.stereo.camera(c).params(), truth.stereo.camera(c).params());
    EXPECT_LT((cal.stereo.T_b_c(c).matrix() - truth.stereo.T_b_c(c).matrix()).norm(), 1e-9);
  }
  int frames = 0, imus = 0;
  TimeNs last_frame = 0;
  DatasetEvent ev;
  while (reader.next(&ev)) {
    if (ev.type == DatasetEvent::Type::kFrame) {
      EXPECT_EQ(ev.frame.left.cols, 752);
      EXPECT_EQ(ev.frame.right.rows, 480);
      if (frames > 0) {
        EXPECT_EQ(ev.frame.t - last_frame, 50000000);
      }
      last_frame = ev.frame.t;
      ++frames;
    } else {
      ++imus;
    }
  }
  EXPECT_EQ(frames, 13);
  EXPECT_EQ(imus, 121);
  // Ground truth rows are the states at the IMU stamps; the first is at rest.
  const auto gt = readEurocGroundTruth(*reader.groundTruthPath());
  ASSERT_EQ(gt.size(), 121u);
  EXPECT_EQ(gt[0].t, 1403715273262142976LL);
  EXPECT_EQ(gt[0].v_w.norm(), 0.0);
  EXPECT_GT(gt.back().v_w.norm(), 0.01);
}

TEST(Simulate, TrueStereoMatchesSatisfyTheEpipolarConstraintAndLookAlike) {
  const CleanRun& run = cleanRun();
  const fs::path mav0 = run.dir / "mav0";
  const std::string name = frameNames(mav0)[8];
  const cv::Mat depth = readDepthImage((mav0 / "truth" / "depth" / (name + ".bin")).string());
  const cv::Mat left = cv::imread((mav0 / "cam0" / "data" / (name + ".png")).string(), 0);
  const cv::Mat right = cv::imread((mav0 / "cam1" / "data" / (name + ".png")).string(), 0);
  const StereoCalibration rig = eurocRig().stereo;
  const Mat3 E = rig.essential();
  double max_epi = 0.0;
  int n = 0, similar = 0;
  for (int y = 20; y < 460; y += 23) {
    for (int x = 20; x < 732; x += 29) {
      Vec2 uv_r;
      if (!trueStereoMatch(depth, Vec2(x, y), rig, &uv_r)) continue;
      Vec3 zl, zr;
      ASSERT_TRUE(rig.camera(0).unproject(Vec2(x, y), &zl));
      ASSERT_TRUE(rig.camera(1).unproject(uv_r, &zr));
      max_epi = std::max(max_epi, std::abs(zl.dot(E * zr)));
      ++n;
      // Same surface point: the two noise-free images agree there (up to view-dependent
      // sampling), unless the point is occluded in the right view.
      const int xr = static_cast<int>(std::lround(uv_r.x())),
                yr = static_cast<int>(std::lround(uv_r.y()));
      if (xr < 2 || yr < 2 || xr > 749 || yr > 477) continue;
      const double diff = cv::norm(left(cv::Rect(x - 2, y - 2, 5, 5)),
                                   right(cv::Rect(xr - 2, yr - 2, 5, 5)), cv::NORM_L1) /
                          25.0;
      similar += diff < 12.0;
    }
  }
  std::printf("[ measured ] %d true stereo matches: max |z_l^T E z_r| %.2g, %d look alike\n", n,
              max_epi, similar);
  EXPECT_GT(n, 300);
  EXPECT_LT(max_epi, 1e-6);
  EXPECT_GT(similar, 0.7 * n);
}

TEST(Simulate, TrueTemporalMatchesFollowTheGroundTruthMotion) {
  const CleanRun& run = cleanRun();
  const fs::path mav0 = run.dir / "mav0";
  const auto names = frameNames(mav0);
  const auto gt =
      readEurocGroundTruth((mav0 / "state_groundtruth_estimate0" / "data.csv").string());
  auto pose = [&](const std::string& name) {
    const TimeNs t = std::stoll(name);
    for (const auto& g : gt)
      if (g.t == t) return g.T_w_b * eurocRig().stereo.T_b_c(0);
    ADD_FAILURE() << "no ground truth at " << name;
    return SE3();
  };
  const std::string a = names[10], b = names[12];
  const cv::Mat da = readDepthImage((mav0 / "truth" / "depth" / (a + ".bin")).string());
  const cv::Mat db = readDepthImage((mav0 / "truth" / "depth" / (b + ".bin")).string());
  const cv::Mat ia = cv::imread((mav0 / "cam0" / "data" / (a + ".png")).string(), 0);
  const cv::Mat ib = cv::imread((mav0 / "cam0" / "data" / (b + ".png")).string(), 0);
  const CameraModel& cam = eurocRig().stereo.camera(0);
  int n = 0, similar = 0;
  double moved = 0.0;
  for (int y = 20; y < 460; y += 31) {
    for (int x = 20; x < 732; x += 37) {
      Vec2 uv_b;
      if (!trueTemporalMatch(da, Vec2(x, y), pose(a), pose(b), cam, &uv_b, &db)) continue;
      const int xb = static_cast<int>(std::lround(uv_b.x())),
                yb = static_cast<int>(std::lround(uv_b.y()));
      if (xb < 2 || yb < 2 || xb > 749 || yb > 477) continue;
      ++n;
      moved += (uv_b - Vec2(x, y)).norm();
      const double diff = cv::norm(ia(cv::Rect(x - 2, y - 2, 5, 5)),
                                   ib(cv::Rect(xb - 2, yb - 2, 5, 5)), cv::NORM_L1) /
                          25.0;
      similar += diff < 12.0;
    }
  }
  std::printf("[ measured ] %d temporal matches over 0.1 s, mean flow %.1f px, %d look alike\n", n,
              moved / std::max(n, 1), similar);
  EXPECT_GT(n, 150);
  EXPECT_GT(moved / n, 1.0);  // the camera really moved
  EXPECT_GT(similar, 0.7 * n);
}

TEST(Simulate, SameSeedGivesByteIdenticalOutput) {
  SimOptions o;
  o.seed = 3;
  o.duration_s = 0.1;
  o.standstill_s = 0.05;
  o.truth = true;
  o.degradations = parseDegradations("flicker,occlusion:0.8,dynamic:1,blur:0.2,lowlight:0.3");
  o.imu_error_level = 1.0;
  o.trigger_offset_s = 0.003;
  const fs::path a = tmpDir("seed_a"), b = tmpDir("seed_b");
  o.out_dir = a.string();
  o.threads = 2;
  simulate(o);
  o.out_dir = b.string();
  o.threads = 1;  // scheduling must not matter
  simulate(o);
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(b / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 15);
  EXPECT_TRUE(fs::exists(a / "mav0" / "truth" / "dynamic"));
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Simulate, RendersAlongARecordedEurocTrajectory) {
  SimOptions o;
  o.out_dir = tmpDir("recorded").string();
  o.trajectory_file = std::string(GVIO_SHARED_DIR) + "/fixtures/euroc-gt/V1_01_easy.txt";
  o.duration_s = 0.2;
  o.noise_free = true;
  const SimSummary s = simulate(o);
  EXPECT_EQ(s.frames, 5);
  const auto gt = readEurocGroundTruth(o.out_dir + "/mav0/state_groundtruth_estimate0/data.csv");
  const auto rec = readTrajectory(o.trajectory_file);
  // Same clock and the same place as the recording (the fit smooths by millimetres).
  EXPECT_EQ(gt.front().t, rec.front().t);
  EXPECT_LT((gt.front().T_w_b.translation() - rec.front().T_w_b.translation()).norm(), 0.01);
  fs::remove_all(o.out_dir);
}

// --imu-from: the recorded IMU rows are copied as they are (same clock as --trajectory), and
// they agree with the IMU synthesized from the fitted trajectory up to the sensor's bias,
// noise and vibration. A wrong time base, frame or gravity sign would not.
TEST(Simulate, RealImuFromARecordedDatasetIsCopiedAndAgreesWithTheTrajectory) {
  const std::string dataset = std::string(GVIO_SHARED_DIR) + "/fixtures/euroc/V1_01_static95";
  const std::string gt_file = std::string(GVIO_SHARED_DIR) + "/fixtures/euroc-gt/V1_01_easy.txt";
  const std::vector<ImuSample> real = readImuCsv(dataset + "/mav0/imu0/data.csv");
  ASSERT_GT(real.size(), 20000u);

  SimOptions o;
  o.out_dir = tmpDir("imu_from").string();
  o.trajectory_file = gt_file;
  o.imu_from = dataset;
  o.duration_s = 0.3;
  o.supersample = 1;
  simulate(o);
  const fs::path mav0 = fs::path(o.out_dir) / "mav0";
  const std::vector<ImuSample> copied = readImuCsv((mav0 / "imu0/data.csv").string());
  ASSERT_FALSE(copied.empty());
  auto first = std::find_if(real.begin(), real.end(),
                            [&](const ImuSample& s) { return s.t == copied.front().t; });
  ASSERT_NE(first, real.end());
  ASSERT_LE(copied.size(), size_t(real.end() - first));
  EXPECT_NEAR(copied.size(), 0.3 * 200, 2);
  for (size_t i = 0; i < copied.size(); ++i) {
    const ImuSample& a = copied[i];
    const ImuSample& b = *(first + i);
    ASSERT_EQ(a.t, b.t);
    ASSERT_NEAR((a.gyro - b.gyro).norm(), 0.0, 1e-12);
    ASSERT_NEAR((a.accel - b.accel).norm(), 0.0, 1e-12);
  }
  for (const GroundTruthState& g :
       readEurocGroundTruth((mav0 / "state_groundtruth_estimate0/data.csv").string())) {
    EXPECT_EQ(g.b_g, Vec3::Zero());  // unknown for real data: written as 0
    EXPECT_EQ(g.b_a, Vec3::Zero());
  }
  EXPECT_NE(slurp(fs::path(o.out_dir) / "README.md").find("real, from"), std::string::npos);
  fs::remove_all(o.out_dir);

  // Agreement over 5-11 s of V1_01 (take-off and flight), sample by sample at the real
  // stamps, both sensors averaged over 0.25 s (the rotors' vibration is far above the
  // trajectory's bandwidth) after removing the mean difference (the biases).
  const SplineTrajectory traj = fitTrajectory(readTrajectory(gt_file), 12.0);
  auto residuals = [&](double shift_s, double* gyro_rms, double* accel_rms) {
    std::vector<Vec3> dg, da;
    for (const ImuSample& s : real) {
      const double t = nsToSec(s.t - traj.origin());
      if (t < 5.0 || t > 11.0) continue;
      const ImuSample ideal = idealImu(traj, s.t + secToNs(shift_s));
      dg.push_back(s.gyro - ideal.gyro);
      da.push_back(s.accel - ideal.accel);
    }
    auto rms = [](const std::vector<Vec3>& d) {
      Vec3 mean = Vec3::Zero();
      for (const Vec3& v : d) mean += v / d.size();
      double sum = 0;
      int n = 0;
      for (size_t i = 0; i + 50 <= d.size(); i += 50, ++n) {
        Vec3 m = Vec3::Zero();
        for (size_t j = i; j < i + 50; ++j) m += (d[j] - mean) / 50.0;
        sum += m.squaredNorm();
      }
      return std::sqrt(sum / n);
    };
    *gyro_rms = rms(dg);
    *accel_rms = rms(da);
  };
  double g0, a0, g1, a1;
  residuals(0.0, &g0, &a0);
  residuals(0.05, &g1, &a1);
  std::printf("real vs synthesized IMU, V1_01 5-11 s, 0.25 s means: gyro rms %.4f rad/s, accel "
              "rms %.3f m/s^2; with the clock off by 0.05 s: %.4f, %.3f\n", g0, a0, g1, a1);
  EXPECT_LT(g0, 0.02);
  EXPECT_LT(a0, 0.2);
  EXPECT_GT(g1, 3 * g0);  // the comparison can tell a wrong clock (0.0085 vs 0.037 measured)
}

TEST(Simulate, RejectsBadInputWithAClearMessage) {
  SimOptions o;
  o.out_dir = tmpDir("bad").string();
  o.trajectory_file = "/nonexistent/traj.txt";
  EXPECT_THROW(simulate(o), std::runtime_error);
  o.trajectory_file.clear();
  o.duration_s = -1;
  EXPECT_THROW(simulate(o), std::invalid_argument);
}

TEST(DepthFile, RoundTripsAndRejectsGarbage) {
  const fs::path dir = tmpDir("depth");
  fs::create_directories(dir);
  cv::Mat d(4, 5, CV_32F);
  for (int i = 0; i < 20; ++i) d.at<float>(i / 5, i % 5) = 0.5f * i;
  writeDepthImage((dir / "d.bin").string(), d);
  EXPECT_EQ(fs::file_size(dir / "d.bin"), 16u + 20 * 4);
  const cv::Mat r = readDepthImage((dir / "d.bin").string());
  EXPECT_EQ(cv::norm(r, d, cv::NORM_INF), 0.0);
  std::ofstream((dir / "bad.bin").string()) << "not a depth file at all";
  EXPECT_THROW(readDepthImage((dir / "bad.bin").string()), std::runtime_error);
  double z;
  EXPECT_TRUE(depthAt(d, Vec2(2, 1), &z));
  EXPECT_EQ(z, 3.5);
  EXPECT_FALSE(depthAt(d, Vec2(0, 0), &z));  // 0 = no surface
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gvio::sim
