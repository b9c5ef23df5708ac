// TUM-VI (exported ASL layout, 16-bit images, mocap0 ground truth, Kalibr camchain), 4Seasons
// (times.txt/imu.txt/GNSSPoses.txt + calibration folder) and layout detection, on small
// datasets written at test time in their published formats, plus bad input for each.
#include <gtest/gtest.h>

#include "gvio/io/io_test_util.hpp"
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "gvio/io/dataset_catalog.hpp"
#include "gvio/io/dataset_open.hpp"
#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/fourseasons_reader.hpp"
#include "gvio/io/rosbag_io.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio {
namespace {

namespace fs = std::filesystem;

const std::string kShared = GVIO_SHARED_DIR;
const std::string kTumviChain = kShared + "/fixtures/calib/tum_vi/kalibr_imucam_chain.yaml";
const std::string kTumviImu = kShared + "/fixtures/calib/tum_vi/kalibr_imu_chain.yaml";

using test::errorOf;
using test::has;
bool anyHas(const std::vector<std::string>& v, const std::string& n) {
  for (const auto& s : v)
    if (has(s, n)) return true;
  return false;
}

fs::path tempDir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("gvio_ds_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// ------------------------------------------------------------------------ TUM-VI

constexpr TimeNs kTum0 = 1520530308199447626LL;

// 6 frames at 20 Hz of 16-bit 512x512 images; mocap0 (120 Hz) only over the first 3 frames.
fs::path writeTumvi(const std::string& tag) {
  const fs::path root = tempDir(tag) / "dataset-room1_512_16";
  const fs::path mav0 = root / "mav0";
  for (const char* c : {"cam0", "cam1"}) {
    fs::create_directories(mav0 / c / "data");
    std::ofstream csv(mav0 / c / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int i = 0; i < 6; ++i) {
      const TimeNs t = kTum0 + i * 50000000LL;
      cv::Mat img(512, 512, CV_16UC1);
      for (int r = 0; r < 512; ++r)
        for (int k = 0; k < 512; ++k) img.at<uint16_t>(r, k) = static_cast<uint16_t>((r * 512 + k + i * 977) * 37 % 65536);
      cv::imwrite((mav0 / c / "data" / (std::to_string(t) + ".png")).string(), img);
      csv << t << "," << t << ".png\n";
    }
  }
  fs::create_directories(mav0 / "imu0");
  std::ofstream imu(mav0 / "imu0" / "data.csv");
  imu << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
         "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (TimeNs t = kTum0 - 20000000; t <= kTum0 + 300000000; t += 5000000)
    imu << t << ",0.01,-0.02,0.03,9.7,0.1,-0.2\n";
  fs::create_directories(mav0 / "mocap0");
  std::ofstream gt(mav0 / "mocap0" / "data.csv");
  gt << "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
  for (TimeNs t = kTum0 - 10000000; t <= kTum0 + 110000000; t += 8333333)
    gt << t << ",0.84178,-0.21934,1.24997,0.99965,0.00374,0.00972,-0.02433\n";
  return root;
}

TEST(TumVi, DetectsLayoutReads16BitAndMocapGroundTruth) {
  const fs::path root = writeTumvi("tumvi");
  EXPECT_EQ(detectDatasetFormat(root.string()), "tumvi");
  DatasetConfig cfg;
  cfg.calibration = kTumviChain;
  cfg.imu_calibration = kTumviImu;
  auto r = openDataset(root.string(), cfg);
  EXPECT_EQ(r->numFrames(), 6u);
  EXPECT_EQ(r->calibration().stereo.camera(0).type(), "kannala-brandt");
  EXPECT_NEAR(r->calibration().stereo.baseline(), 0.1011, 1e-3);
  EXPECT_NEAR(r->calibration().imu.accel_noise_density, 0.0028, 1e-12);  // TUM-VI's values
  ASSERT_TRUE(r->groundTruthPath());
  EXPECT_TRUE(has(*r->groundTruthPath(), "mocap0/data.csv"));
  EXPECT_EQ(readTrajectory(*r->groundTruthPath()).size(), 15u);
  // Frames 0..2 lie inside the mocap span (+- 20 ms): 3 of 6, and the reader says so.
  EXPECT_TRUE(anyHas(r->warnings(), "ground truth covers only part of the sequence: 1 (first: 3 of 6 frames (50%)"))
      << (r->warnings().empty() ? "" : r->warnings()[0]);
  DatasetEvent e;
  int frames = 0;
  while (r->next(&e)) {
    if (e.type != DatasetEvent::Type::kFrame) continue;
    ASSERT_EQ(e.frame.left.type(), CV_8UC1);
    const cv::Mat raw = cv::imread((root / "mav0/cam0/data" / (std::to_string(e.frame.t) + ".png")).string(),
                                   cv::IMREAD_UNCHANGED);
    ASSERT_EQ(raw.type(), CV_16UC1);
    for (const auto& [row, col] : {std::pair{0, 0}, std::pair{100, 333}, std::pair{511, 511}})
      EXPECT_EQ(e.frame.left.at<uint8_t>(row, col), raw.at<uint16_t>(row, col) >> 8);  // 16 -> 8 bit
    ++frames;
  }
  EXPECT_EQ(frames, 6);
  fs::remove_all(root.parent_path());
}

TEST(TumVi, MissingCalibrationAndBadCamchain) {
  const fs::path root = writeTumvi("tumvi_bad");
  const std::string e = errorOf([&] { openDataset(root.string(), DatasetConfig{}); });
  EXPECT_TRUE(has(e, "TUM-VI calibration not found")) << e;
  EXPECT_TRUE(has(e, "configs/tumvi.yaml")) << e;
  DatasetConfig cfg;
  cfg.calibration = "no/such/camchain.yaml";
  EXPECT_TRUE(has(errorOf([&] { openDataset(root.string(), cfg, "/nonexistent"); }),
                  "no/such/camchain.yaml: not found (dataset.calibration; also tried in /nonexistent)"));
  // A camchain for another resolution (EuRoC's 752x480) is caught at the first image.
  cfg.calibration = kShared + "/fixtures/calib/euroc_mav/kalibr_imucam_chain.yaml";
  auto r = openDataset(root.string(), cfg);
  DatasetEvent ev;
  const std::string e2 = errorOf([&] { while (r->next(&ev)) {} });
  EXPECT_TRUE(has(e2, "image is 512x512")) << e2;
  // The camchain found inside the sequence (dso/camchain.yaml) is used without any config.
  fs::create_directories(root / "dso");
  fs::copy_file(kTumviChain, root / "dso" / "camchain.yaml");
  EXPECT_EQ(openDataset(root.string(), DatasetConfig{})->calibration().stereo.camera(1).width(), 512);
  fs::remove_all(root.parent_path());
}

// ------------------------------------------------------------------------ 4Seasons

constexpr TimeNs k4s0 = 1610026081436281088LL;

struct FourSeasons {
  fs::path root, rec, calib;
};

// 4 images listed among 6 times.txt rows (2 without images), 2000 Hz IMU, 3 GNSS poses.
// Raw cam0 T_cam_imu: a 90-degree rotation and (0.1, 0.2, 0.3); rectified baseline 0.3005.
FourSeasons write4Seasons(const std::string& tag) {
  FourSeasons d;
  d.root = tempDir(tag);
  d.rec = d.root / "office_2021-01-07_12-04-03";
  d.calib = d.root / "calibration";
  fs::create_directories(d.calib);
  std::ofstream(d.calib / "undistorted_calib_0.txt")
      << "Pinhole 501.4757919305817 501.4757919305817 421.7953735163109 167.65799492501083 0 0 0 0\n800 400\ncrop\n800 400\n";
  std::ofstream(d.calib / "undistorted_calib_1.txt")
      << "Pinhole 501.4757919305817 501.4757919305817 421.7953735163109 167.65799492501083 0 0 0 0\n800 400\ncrop\n800 400\n";
  std::ofstream(d.calib / "undistorted_calib_stereo.txt")
      << "1 0 0 -0.3004961618953472\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  std::ofstream chain(d.calib / "camchain.yaml");
  for (int i = 0; i < 2; ++i) {
    chain << "cam" << i << ":\n  T_cam_imu:\n  - [0, -1, 0, " << (i == 0 ? 0.1 : -0.2) << "]\n  - [1, 0, 0, 0.2]\n"
          << "  - [0, 0, 1, 0.3]\n  - [0, 0, 0, 1]\n  camera_model: pinhole\n"
          << "  distortion_coeffs: [-0.035598, -0.0050937, 0.019716, -0.015833]\n"
          << "  distortion_model: equidistant\n  intrinsics: [527.99907, 527.96350, 399.18451, 172.81931]\n"
          << "  resolution: [800, 400]\n";
  }
  chain.close();
  for (const char* c : {"cam0", "cam1"}) fs::create_directories(d.rec / "undistorted_images" / c);
  std::ofstream times(d.rec / "times.txt");
  for (int i = 0; i < 6; ++i) {
    const TimeNs t = k4s0 + i * 33000000LL;
    char sec[64];
    std::snprintf(sec, sizeof sec, "%.9f", t * 1e-9);
    times << t << " " << sec << " 0.0866\n";
    if (i == 2 || i == 5) continue;  // times.txt has more rows than images
    for (const char* c : {"cam0", "cam1"})
      cv::imwrite((d.rec / "undistorted_images" / c / (std::to_string(t) + ".png")).string(),
                  cv::Mat(400, 800, CV_8UC1, cv::Scalar(40 + i)));
  }
  times.close();
  std::ofstream imu(d.rec / "imu.txt");
  imu << "# timestamp wx wy wz ax ay az\n";
  for (TimeNs t = k4s0 - 1000000; t <= k4s0 + 200000000; t += 500000) imu << t << " 0.001 0.002 0.003 0.1 9.8 -0.3\n";
  imu.close();
  std::ofstream gnss(d.rec / "GNSSPoses.txt");
  gnss << "# timestamp, translation (x y z), rotation (x y z w), scale, fusion quality, v3 quality\n";
  for (int i = 0; i < 3; ++i)
    gnss << (k4s0 + i * 66000000LL) << ", " << 1.0 + i << ", 2.0, 3.0, 0, 0, 0.7071067811865476, 0.7071067811865476, 2.0, 1, 1\n";
  return d;
}

TEST(FourSeasons, ReadsRecordingCalibrationAndBodyFrameGroundTruth) {
  const FourSeasons d = write4Seasons("4s");
  EXPECT_EQ(detectDatasetFormat(d.rec.string()), "4seasons");
  DatasetConfig cfg;
  cfg.imu_accel_noise_density = 0.006;
  auto r = openDataset(d.rec.string(), cfg);
  auto* fr = dynamic_cast<FourSeasonsReader*>(r.get());
  ASSERT_NE(fr, nullptr);
  EXPECT_EQ(fr->calibrationDir(), d.calib.string());  // found beside the recording
  EXPECT_EQ(r->numFrames(), 4u);
  EXPECT_TRUE(anyHas(r->warnings(), "times.txt: rows without both images, skipped: 2"));
  const auto& st = r->calibration().stereo;
  EXPECT_EQ(st.camera(0).type(), "pinhole-radtan");
  EXPECT_NEAR(st.baseline(), 0.3004961618953472, 1e-12);
  // cam1 sits 0.3005 m along cam0's +x (right camera).
  EXPECT_NEAR(st.T_c1_c0().inverse().translation().x(), 0.3004961618953472, 1e-12);
  EXPECT_NEAR(st.rate_hz(), 1e9 / 33e6, 1e-6);
  EXPECT_NEAR(r->calibration().imu.rate_hz, 2000.0, 1e-6);
  EXPECT_NEAR(r->calibration().imu.accel_noise_density, 0.006, 1e-15);
  // Ground truth: T_w_i = T_w_c0 (translation x scale 2) * T_c0_i.
  ASSERT_EQ(fr->groundTruth().size(), 3u);
  Mat4 Tci;
  Tci << 0, -1, 0, 0.1, 1, 0, 0, 0.2, 0, 0, 1, 0.3, 0, 0, 0, 1;
  const SE3 T_w_c0(Quat(0.7071067811865476, 0, 0, 0.7071067811865476), Vec3(2.0 * 2.0, 4.0, 6.0));
  const SE3 expect = T_w_c0 * SE3(so3::normalize(Tci.block<3, 3>(0, 0)), Vec3(0.1, 0.2, 0.3));
  EXPECT_LT((fr->groundTruth()[1].T_w_b.matrix() - expect.matrix()).norm(), 1e-9);
  ASSERT_TRUE(r->groundTruthPath());
  EXPECT_EQ(readTrajectory(*r->groundTruthPath()).size(), 3u);
  DatasetEvent e;
  std::vector<int> values;
  size_t imu = 0;
  while (r->next(&e)) {
    if (e.type == DatasetEvent::Type::kFrame) values.push_back(e.frame.left.at<uint8_t>(0, 0));
    else ++imu;
  }
  EXPECT_EQ(values, (std::vector<int>{40, 41, 43, 44}));
  // 0.5 ms samples from t0 through t0 + 132 ms (the last frame), plus the first one after it.
  EXPECT_EQ(imu, 265u + 1u);
  const std::string gt = *r->groundTruthPath();
  r.reset();
  EXPECT_FALSE(fs::exists(gt));
  fs::remove_all(d.root);
}

TEST(FourSeasons, DistortedImagesUseTheKb4Camchain) {
  const FourSeasons d = write4Seasons("4s_raw");
  DatasetConfig cfg;
  cfg.fourseasons_images = "distorted";
  const std::string e = errorOf([&] { openDataset(d.rec.string(), cfg); });
  EXPECT_TRUE(has(e, "distorted_images/cam0: missing folder")) << e;
  fs::create_directories(d.rec / "distorted_images");
  fs::copy(d.rec / "undistorted_images", d.rec / "distorted_images", fs::copy_options::recursive);
  auto r = openDataset(d.rec.string(), cfg);
  EXPECT_EQ(r->calibration().stereo.camera(0).type(), "kannala-brandt");
  EXPECT_NEAR(r->calibration().stereo.baseline(), 0.3, 1e-12);
  fs::remove_all(d.root);
}

TEST(FourSeasons, BadInputNamesTheFileAndLine) {
  FourSeasons d = write4Seasons("4s_bad");
  // No calibration folder anywhere.
  fs::rename(d.calib, d.root / "elsewhere");
  std::string e = errorOf([&] { openDataset(d.rec.string(), DatasetConfig{}); });
  EXPECT_TRUE(has(e, "4Seasons calibration not found")) << e;
  EXPECT_TRUE(has(e, "calibration.zip")) << e;
  DatasetConfig cfg;
  cfg.calibration = (d.root / "elsewhere").string();  // named explicitly: found
  EXPECT_EQ(openDataset(d.rec.string(), cfg)->numFrames(), 4u);
  // Broken files, one at a time.
  const auto broken = [&](const std::string& file, const std::string& text, const std::string& want) {
    const fs::path p = (has(file, "calib") ? d.root / "elsewhere" : d.rec) / fs::path(file).filename();
    std::ifstream in(p);
    const std::string keep((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    std::ofstream(p) << text;
    const std::string err = errorOf([&] { openDataset(d.rec.string(), cfg); });
    EXPECT_TRUE(has(err, want)) << file << ": " << err;
    std::ofstream(p) << keep;
  };
  broken("GNSSPoses.txt", "1610026081436281088, 1, 2, 3, 0, 0, 0, 1\n", "GNSSPoses.txt:1: expected 't(ns),tx,ty,tz,qx,qy,qz,qw,scale");
  broken("GNSSPoses.txt", "1610026081436281088, 1, 2, x, 0, 0, 0, 1, 1, 1, 1\n", "GNSSPoses.txt:1: field 4 'x'");
  broken("GNSSPoses.txt", "1610026081436281088, 1, 2, 3, 0, 0, 0, 1, 0, 1, 1\n", "scale '0' must be > 0");
  broken("imu.txt", "# c\n1610026081436281088 1 2 3 4 5\n", "imu.txt:2: expected 7 fields");
  broken("imu.txt", "", "imu.txt: fewer than 2 usable IMU samples");
  broken("times.txt", "abc 1.0 0.1\n", "times.txt:1: expected 'frame_id(ns) t(s) exposure(ms)'");
  broken("times.txt", "1 0.000000001 0.1\n", "times.txt: no row has both cam0 and cam1 images");
  broken("calib/undistorted_calib_0.txt", "Pinhole 1 2\n800 400\n", "undistorted_calib_0.txt:1: expected '<Model> fx fy cx cy");
  broken("calib/undistorted_calib_0.txt", "Fisheye62 1 1 1 1\n800 400\n", "unknown camera model 'Fisheye62'");
  broken("calib/undistorted_calib_stereo.txt", "2 0 0 -0.3\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", "not a rigid transform");
  broken("calib/undistorted_calib_stereo.txt", "1 0 0\n", "expected a 4x4");
  // The image download's trimmed undistorted_images/times.txt is preferred when present.
  std::ofstream(d.rec / "undistorted_images" / "times.txt") << k4s0 << " 1.0 0.1\n" << (k4s0 + 33000000) << " 1.033 0.1\n";
  EXPECT_EQ(openDataset(d.rec.string(), cfg)->numFrames(), 2u);
  fs::remove(d.rec / "undistorted_images" / "times.txt");
  // A missing GNSSPoses.txt is not an error: the run has no ATE, and says so.
  fs::remove(d.rec / "GNSSPoses.txt");
  auto r = openDataset(d.rec.string(), cfg);
  EXPECT_FALSE(r->groundTruthPath());
  EXPECT_TRUE(anyHas(r->warnings(), "GNSSPoses.txt: missing"));
  // Images whose size differs from the calibration.
  cv::imwrite((d.rec / "undistorted_images/cam1" / (std::to_string(k4s0) + ".png")).string(), cv::Mat(10, 10, CV_8UC1));
  DatasetEvent ev;
  e = errorOf([&] { while (r->next(&ev)) {} });
  EXPECT_TRUE(has(e, "image is 10x10 but the calibration of cam1 is 800x400")) << e;
  fs::remove_all(d.root);
}

// ------------------------------------------------------------------------ detection

TEST(DatasetOpen, DetectsLayoutsAndRejectsOthers) {
  EXPECT_EQ(detectDatasetFormat(kShared + "/fixtures/euroc/V1_01_static95"), "euroc");
  EXPECT_EQ(detectDatasetFormat(kShared + "/fixtures/euroc/V1_01_static95/mav0"), "euroc");
  EXPECT_EQ(detectDatasetFormat(kShared + "/fixtures/rosbag/serpent-imu-up-10msg"), "rosbag");
  EXPECT_EQ(detectDatasetFormat(kShared + "/fixtures/rosbag/serpent-imu-up-10msg/imu_up_10msg.bag"), "rosbag");
  EXPECT_TRUE(has(errorOf([] { detectDatasetFormat("/nonexistent/seq"); }), "dataset not found"));
  EXPECT_TRUE(has(errorOf([] { detectDatasetFormat(kShared + "/fixtures/calib"); }), "not a dataset gvio knows"));
  EXPECT_TRUE(has(errorOf([] { detectDatasetFormat(kShared + "/fixtures/README.md"); }), "not a .bag"));
  DatasetConfig cfg;
  cfg.format = "euroc";
  EXPECT_EQ(openDataset(kShared + "/fixtures/euroc/V1_01_static95", cfg)->numFrames(), 95u);
  // A bag without calibration anywhere.
  const std::string bag = kShared + "/fixtures/rosbag/serpent-imu-up-10msg/imu_up_10msg.bag";
  const std::string e = errorOf([&] { openDataset(bag, DatasetConfig{}); });
  EXPECT_TRUE(has(e, "carries no calibration")) << e;
  if (rosbagSupported()) {
    cfg = DatasetConfig{};
    cfg.calibration = kTumviChain;
    const std::string e2 = errorOf([&] { openDataset(bag, cfg); });
    EXPECT_TRUE(has(e2, "no topic '/cam0/image_raw'")) << e2;
    EXPECT_TRUE(has(e2, "/imu [sensor_msgs/Imu, 10]")) << e2;
  }
}

}  // namespace
}  // namespace gvio

namespace gvio {
namespace {

TEST(DatasetCatalog, PaperTableOrderAndLookupUnderARoot) {
  std::vector<std::string> missing;
  const auto paper = resolveDatasets({"paper"}, "", &missing);
  EXPECT_TRUE(paper.empty());  // nothing found without a root...
  EXPECT_EQ(missing.size(), 11u + 12u + 7u);  // ...and all 30 columns of the paper's table missing
  std::vector<std::string> labels;
  for (const auto& e : knownSequences())
    if (e.group != "4Seasons+") labels.push_back(e.label);
  ASSERT_GE(labels.size(), 30u);
  EXPECT_EQ(labels[0], "MH01");
  EXPECT_EQ(labels[10], "V203");
  EXPECT_EQ(labels[11], "cd-n");
  EXPECT_EQ(labels[22], "pl-h");
  EXPECT_EQ(labels[23], "ot1");
  EXPECT_EQ(labels[29], "cl3");

  const fs::path root = tempDir("catalog");
  fs::create_directories(root / "machine_hall" / "MH_02_easy" / "mav0");
  fs::create_directories(root / "viode" / "parking_lot");
  std::ofstream(root / "viode" / "parking_lot" / "3_high.bag") << "x";
  fs::create_directories(root / "recording_2021-01-07_14-36-17");  // official zip name
  fs::create_directories(root / "dataset-room3_512_16");
  missing.clear();
  const auto found = resolveDatasets({"euroc", "pl-h", "cl2", "room3", "V1_01_easy"}, root.string(), &missing);
  ASSERT_EQ(found.size(), 4u);
  EXPECT_EQ(found[0].label, "MH02");
  EXPECT_EQ(found[0].path, (root / "machine_hall" / "MH_02_easy").string());
  EXPECT_EQ(found[1].path, (root / "viode" / "parking_lot" / "3_high.bag").string());
  EXPECT_EQ(found[2].group, "4Seasons");
  EXPECT_EQ(found[3].group, "TUM-VI");
  EXPECT_EQ(missing.size(), 10u + 1u);  // the other EuRoC sequences and V1_01_easy
  EXPECT_TRUE(has(errorOf([&] { resolveDatasets({"MH_06"}, root.string(), nullptr); }), "groups: euroc, viode"));
  const auto plain = resolveDatasets({kShared + "/fixtures/euroc/V1_01_static95"}, "", nullptr);
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_EQ(plain[0].label, "V1_01_static95");
  // Any name under --root resolves (ROOT/a, ROOT/b), not only the catalog's names.
  fs::create_directories(root / "my_seq_a");
  fs::create_directories(root / "b");
  const auto under = resolveDatasets({"my_seq_a", "b"}, root.string(), nullptr);
  ASSERT_EQ(under.size(), 2u);
  EXPECT_EQ(under[0].path, (root / "my_seq_a").string());
  EXPECT_EQ(under[0].label, "my_seq_a");
  EXPECT_EQ(under[1].path, (root / "b").string());
  EXPECT_TRUE(has(errorOf([&] { resolveDatasets({"nope"}, root.string(), nullptr); }),
                  "(as given or under --root " + root.string() + ")"));
  fs::remove_all(root);
}

}  // namespace
}  // namespace gvio
