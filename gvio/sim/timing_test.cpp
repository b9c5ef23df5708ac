// --time-offset and --trigger-offset against their definitions: an image exposed at true time
// t is stamped t - time_offset (Kalibr: t_imu = t_cam + offset), cam1 exposes trigger_offset
// after cam0 under cam0's stamp. The exposures themselves do not move, so every image must be
// byte-identical to the one a run without offsets renders at the same true time.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/sim/simulator.hpp"
#include "gvio/sim/truth.hpp"

namespace gvio::sim {
namespace {
namespace fs = std::filesystem;

fs::path tmpDir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("gvio_timing_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<TimeNs> stamps(const fs::path& mav0, int cam) {
  std::vector<TimeNs> out;
  std::ifstream in(mav0 / ("cam" + std::to_string(cam)) / "data.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    const std::string name = line.substr(0, line.find(','));
    EXPECT_EQ(line, name + "," + name + ".png");  // the file is named by its stamp
    out.push_back(std::stoll(name));
  }
  return out;
}

SimOptions baseOptions(const std::string& name) {
  SimOptions o;
  o.out_dir = tmpDir(name).string();
  o.seed = 5;
  o.duration_s = 0.4;
  o.standstill_s = 0.0;  // moving from the first frame
  o.motion = MotionPreset::kFast;
  o.supersample = 1;
  o.truth = true;  // depth truth follows the images' names
  return o;        // with image noise: its streams belong to the exposure, not the stamp
}

// The reference: no offsets. Shared by the tests below.
struct Reference {
  SimOptions o = baseOptions("ref");
  Reference() { simulate(o); }
  ~Reference() { fs::remove_all(o.out_dir); }
  fs::path mav0() const { return fs::path(o.out_dir) / "mav0"; }
};
const Reference& reference() {
  static Reference r;
  return r;
}

std::string image(const fs::path& mav0, int cam, TimeNs stamp) {
  return slurp(mav0 / ("cam" + std::to_string(cam)) / "data" / (std::to_string(stamp) + ".png"));
}

// cam0 pose of the ground truth at time t (linear / slerp between its 200 Hz rows).
SE3 cameraPoseAt(const std::vector<GroundTruthState>& gt, TimeNs t) {
  size_t i = 1;
  while (i + 1 < gt.size() && gt[i].t < t) ++i;
  const double a =
      static_cast<double>(t - gt[i - 1].t) / static_cast<double>(gt[i].t - gt[i - 1].t);
  const Quat q = gt[i - 1].T_w_b.so3().slerp(a, gt[i].T_w_b.so3());
  const Vec3 p = (1 - a) * gt[i - 1].T_w_b.translation() + a * gt[i].T_w_b.translation();
  return SE3(q, p) * eurocRig().stereo.T_b_c(0);
}

// The depth truth of image a (in mav0_a) maps its pixels into image b (in mav0_b) under the
// poses T_a, T_b. Returns the median distance (px) from each predicted position to the best
// matching 7x7 patch of b within +-5 px (a small block matcher), over *n textured points.
double medianMatchShift(const fs::path& mav0_a, TimeNs a, const fs::path& mav0_b, TimeNs b,
                        const SE3& T_a, const SE3& T_b, int* n) {
  auto path = [](const fs::path& mav0, const char* dir, TimeNs t, const char* ext) {
    return (mav0 / dir / (std::to_string(t) + ext)).string();
  };
  const cv::Mat da = readDepthImage(path(mav0_a, "truth/depth", a, ".bin"));
  const cv::Mat ia = cv::imread(path(mav0_a, "cam0/data", a, ".png"), cv::IMREAD_GRAYSCALE);
  const cv::Mat ib = cv::imread(path(mav0_b, "cam0/data", b, ".png"), cv::IMREAD_GRAYSCALE);
  std::vector<double> shifts;
  for (int y = 20; y < 460; y += 23)
    for (int x = 20; x < 732; x += 29) {
      Vec2 uv;
      if (!trueTemporalMatch(da, Vec2(x, y), T_a, T_b, eurocRig().stereo.camera(0), &uv)) continue;
      const int xb = static_cast<int>(std::lround(uv.x())),
                yb = static_cast<int>(std::lround(uv.y()));
      if (xb < 8 || yb < 8 || xb > 743 || yb > 471) continue;
      const cv::Mat pa = ia(cv::Rect(x - 3, y - 3, 7, 7));
      cv::Scalar mean, sd;
      cv::meanStdDev(pa, mean, sd);
      if (sd[0] < 10.0) continue;  // too plain for block matching
      double best = 1e30;
      Vec2 shift = Vec2::Zero();
      for (int dy = -5; dy <= 5; ++dy)
        for (int dx = -5; dx <= 5; ++dx) {
          const double d = cv::norm(pa, ib(cv::Rect(xb + dx - 3, yb + dy - 3, 7, 7)), cv::NORM_L1);
          if (d < best) best = d, shift = Vec2(dx, dy) + Vec2(xb, yb) - uv;
        }
      shifts.push_back(shift.norm());
    }
  *n = static_cast<int>(shifts.size());
  if (shifts.empty()) return 1e9;
  std::nth_element(shifts.begin(), shifts.begin() + shifts.size() / 2, shifts.end());
  return shifts[shifts.size() / 2];
}

TEST(TimeOffset, StampsAreTheExposureTimeMinusTheOffsetAndTheImagesDoNotMove) {
  const Reference& ref = reference();
  const std::vector<TimeNs> ref_stamps = stamps(ref.mav0(), 0);
  ASSERT_EQ(ref_stamps.size(), 9u);
  SimOptions o = baseOptions("offset");
  o.time_offset_s = 0.0237;
  const SimSummary s = simulate(o);
  const fs::path mav0 = fs::path(o.out_dir) / "mav0";
  const std::vector<TimeNs> st = stamps(mav0, 0);
  EXPECT_EQ(stamps(mav0, 1), st);
  // The first exposure would be stamped before the first IMU sample: dropped.
  ASSERT_EQ(st.size(), 8u);
  EXPECT_EQ(s.frames, 8);
  for (size_t i = 0; i < st.size(); ++i) {
    const TimeNs exposure = ref_stamps[i + 1];  // true time, = the stamp without offset
    EXPECT_EQ(st[i], exposure - 23700000);
    for (int c = 0; c < 2; ++c) {
      ASSERT_EQ(image(mav0, c, st[i]), image(ref.mav0(), c, exposure)) << "cam" << c << " " << i;
    }
    const std::string depth = "truth/depth/" + std::to_string(st[i]) + ".bin";
    EXPECT_EQ(slurp(mav0 / depth),
              slurp(ref.mav0() / ("truth/depth/" + std::to_string(exposure) + ".bin")));
  }
  // Directly: the ground truth at stamp + offset is the pose the image was rendered from, not
  // the one at the stamp: the depth truth of image a maps it onto an image b of the reference
  // run (rendered at its stamp, Simulate.TrueTemporalMatchesFollowTheGroundTruthMotion) under
  // that pose only.
  const auto gt = readEurocGroundTruth((mav0 / "state_groundtruth_estimate0/data.csv").string());
  const TimeNs a = st[5], b = ref_stamps[8], S = 23700000;
  const SE3 T_b = cameraPoseAt(gt, b);
  int n_true, n_stamp;
  const double at_true =
      medianMatchShift(mav0, a, ref.mav0(), b, cameraPoseAt(gt, a + S), T_b, &n_true);
  const double at_stamp =
      medianMatchShift(mav0, a, ref.mav0(), b, cameraPoseAt(gt, a), T_b, &n_stamp);
  std::printf(
      "[ measured ] median block-matching shift from the predicted position: %.2f px with "
      "the pose at stamp + offset (%d points), %.2f px at the stamp (%d)\n",
      at_true, n_true, at_stamp, n_stamp);
  EXPECT_GT(n_true, 100);
  EXPECT_LT(at_true, 0.8);
  EXPECT_GT(at_stamp, 1.2);  // 0.47 and 1.66 px measured
  // IMU and ground truth stay on the true clock, untouched.
  EXPECT_EQ(slurp(mav0 / "imu0/data.csv"), slurp(ref.mav0() / "imu0/data.csv"));
  EXPECT_EQ(slurp(mav0 / "state_groundtruth_estimate0/data.csv"),
            slurp(ref.mav0() / "state_groundtruth_estimate0/data.csv"));
  // The estimator is not told: the sensor.yaml files are the reference's; only the README and
  // the truth file carry the offset.
  for (const char* f : {"cam0/sensor.yaml", "cam1/sensor.yaml", "imu0/sensor.yaml"})
    EXPECT_EQ(slurp(mav0 / f), slurp(ref.mav0() / f)) << f;
  EXPECT_NE(slurp(mav0 / "truth/calibration.yaml").find("timeshift_cam_imu: 0.0237\n"),
            std::string::npos);
  EXPECT_NE(slurp(fs::path(o.out_dir) / "README.md").find("| camera-IMU time offset | 0.0237 s"),
            std::string::npos);
  EurocReader reader(o.out_dir);
  EXPECT_EQ(reader.numFrames(), 8u);
  EXPECT_TRUE(reader.warnings().empty());
  fs::remove_all(o.out_dir);
}

TEST(TriggerOffset, RightCameraExposesLaterUnderTheLeftStamp) {
  SimOptions o = baseOptions("trigger");
  o.noise_free = true;  // image noise is drawn per frame: compare the noise-free renders
  SimOptions r = o;
  r.out_dir = tmpDir("trigger_ref").string();
  simulate(r);
  const std::vector<TimeNs> ref_stamps = stamps(fs::path(r.out_dir) / "mav0", 0);
  ASSERT_EQ(ref_stamps.size(), 9u);
  o.trigger_offset_s = 0.05;  // one frame period: cam1 of frame k = cam1 of frame k + 1 without
  o.time_offset_s = -0.031;   // and a negative camera-IMU offset at the same time
  simulate(o);
  const fs::path mav0 = fs::path(o.out_dir) / "mav0", rmav0 = fs::path(r.out_dir) / "mav0";
  const std::vector<TimeNs> st = stamps(mav0, 0);
  EXPECT_EQ(stamps(mav0, 1), st);
  // Exposures 0..7 (the last, at 0.4 s, would be stamped after the last IMU sample).
  ASSERT_EQ(st.size(), 8u);
  for (size_t k = 0; k < st.size(); ++k) {
    EXPECT_EQ(st[k], ref_stamps[k] + 31000000);
    EXPECT_EQ(image(mav0, 0, st[k]), image(rmav0, 0, ref_stamps[k])) << k;
    EXPECT_EQ(image(mav0, 1, st[k]), image(rmav0, 1, ref_stamps[k + 1])) << k;
    // Moving from the start: a synchronised cam1 would differ.
    EXPECT_NE(image(mav0, 1, st[k]), image(rmav0, 1, ref_stamps[k])) << k;
  }
  const std::string truth = slurp(mav0 / "truth/calibration.yaml");
  EXPECT_NE(truth.find("timeshift_cam_imu: -0.031\n"), std::string::npos);
  EXPECT_NE(truth.find("trigger_offset_cam1: 0.05\n"), std::string::npos);
  EurocReader reader(o.out_dir);
  EXPECT_TRUE(reader.warnings().empty());
  fs::remove_all(o.out_dir);
  fs::remove_all(r.out_dir);
}

TEST(ExtrinsicsError, SensorYamlIsOffByTheDrawnRigidMotionAndImagesUseTheTrueRig) {
  const Reference& ref = reference();
  SimOptions o = baseOptions("extrinsics");
  o.extrinsics_error_deg = 2.0;
  o.extrinsics_error_m = 0.02;
  simulate(o);
  const fs::path mav0 = fs::path(o.out_dir) / "mav0";
  for (TimeNs t : stamps(ref.mav0(), 0))
    for (int c = 0; c < 2; ++c) ASSERT_EQ(image(mav0, c, t), image(ref.mav0(), c, t)) << t;
  EXPECT_EQ(slurp(mav0 / "imu0/data.csv"), slurp(ref.mav0() / "imu0/data.csv"));
  SE3 T0, T1;
  readEurocCameraYaml((mav0 / "cam0/sensor.yaml").string(), &T0);
  readEurocCameraYaml((mav0 / "cam1/sensor.yaml").string(), &T1);
  const StereoCalibration truth = eurocRig().stereo;
  const SE3 d0 = T0 * truth.T_b_c(0).inverse(), d1 = T1 * truth.T_b_c(1).inverse();
  // The same rigid error on both cameras: 2 deg and 2 cm, left-right exact.
  EXPECT_NEAR(Eigen::AngleAxisd(d0.rotation()).angle() * 180.0 / M_PI, 2.0, 1e-6);
  EXPECT_NEAR(d0.translation().norm(), 0.02, 1e-6);
  EXPECT_LT((d0.matrix() - d1.matrix()).norm(), 1e-6);
  EXPECT_LT((d0.matrix() - extrinsicsError(o).matrix()).norm(), 1e-6);
  EXPECT_LT(((T1.inverse() * T0).matrix() - truth.T_c1_c0().matrix()).norm(), 1e-6);
  EXPECT_NE(slurp(mav0 / "truth/calibration.yaml").find("extrinsics_error_deg: 2\n"),
            std::string::npos);
  EurocReader reader(o.out_dir);
  EXPECT_TRUE(reader.warnings().empty());
  EXPECT_LT((reader.calibration().stereo.T_b_c(0).matrix() - T0.matrix()).norm(), 1e-12);
  fs::remove_all(o.out_dir);
}

TEST(TimingOptions, RejectOutOfRangeValues) {
  SimOptions o = baseOptions("bad");
  o.time_offset_s = 1.5;
  EXPECT_THROW(simulate(o), std::invalid_argument);
  o.time_offset_s = 0.0;
  o.trigger_offset_s = -0.2;
  EXPECT_THROW(simulate(o), std::invalid_argument);
  o.trigger_offset_s = 0.0;
  o.imu_error_level = 1.5;
  EXPECT_THROW(simulate(o), std::invalid_argument);
  o.imu_error_level = 0.0;
  o.extrinsics_error_deg = -1.0;
  EXPECT_THROW(simulate(o), std::invalid_argument);
}

}  // namespace
}  // namespace gvio::sim
