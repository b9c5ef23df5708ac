// ROS 1 bag reading and writing: the real fixture bags in ../shared/fixtures/rosbag
// (uncompressed, bz2 and lz4 chunks), a write/read round trip through a VIODE-style bag, and
// bad input (missing/unknown topics, wrong types and encodings, truncated and corrupted bags).
#include "gvio/io/rosbag_io.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "gvio/io/io_test_util.hpp"
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

namespace gvio {
namespace {

namespace fs = std::filesystem;

const std::string kBags = std::string(GVIO_SHARED_DIR) + "/fixtures/rosbag";
const std::string kSerpent = kBags + "/serpent-imu-up-10msg/imu_up_10msg.bag";
const std::string kBz2 = kBags + "/robot_localization-test2-imu-odom-bz2/test2.bag";
const std::string kRgb = kBags + "/ros_numpy-test-image-rgb8/test.bag";
const std::string kLz4 = kBags + "/rosbagjs-example-lz4/example-lz4.bag";

#define REQUIRE_ROSBAG() \
  if (!rosbagSupported()) GTEST_SKIP() << "built without the ROS 1 bag libraries"

using test::errorOf;
using test::has;

fs::path tempDir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() /
                     ("gvio_bag_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

RigCalibration smallRig(int w, int h) {
  auto c = std::make_shared<PinholeRadtan>(w, h, std::vector<double>{50, 50, w / 2.0, h / 2.0},
                                           std::vector<double>{});
  RigCalibration rig;
  rig.stereo = StereoCalibration(c, c, SE3(), SE3(Quat::Identity(), Vec3(0.05, 0, 0)));
  return rig;
}

// In-memory stereo-inertial sequence: `frames` frames at 20 Hz (64x48, a pattern that
// encodes the frame and camera), IMU at 200 Hz from 0.1 s before the first frame.
class MemoryDataset final : public DatasetReader {
 public:
  explicit MemoryDataset(int frames, TimeNs t0 = 1500000000123456789LL) : rig_(smallRig(64, 48)) {
    const TimeNs dt_img = 50000000, dt_imu = 5000000;
    for (TimeNs t = t0 - 20 * dt_imu; t <= t0 + (frames - 1) * dt_img + dt_imu; t += dt_imu) {
      DatasetEvent e;
      e.type = DatasetEvent::Type::kImu;
      const double s = static_cast<double>(t - t0) * 1e-9;
      e.imu.t = t;
      e.imu.gyro = Vec3(0.1 * s, -0.2, 0.3 + s);
      e.imu.accel = Vec3(0.5, -9.81 + s, 1.0 / 3.0);
      imu_.push_back(e);
    }
    for (int i = 0; i < frames; ++i) {
      DatasetEvent e;
      e.type = DatasetEvent::Type::kFrame;
      e.frame.t = t0 + i * dt_img;
      e.frame.index = i;
      e.frame.left = pattern(i, 0);
      e.frame.right = pattern(i, 1);
      frames_.push_back(e);
      GroundTruthState g;
      g.t = e.frame.t;
      g.T_w_b = SE3(Quat(Eigen::AngleAxisd(0.1 * i, Vec3::UnitZ())), Vec3(0.2 * i, 1.0, -0.5));
      g.v_w = Vec3(4.0, 0, 0);
      truth.push_back(g);
    }
  }
  static cv::Mat pattern(int i, int cam) {
    cv::Mat m(48, 64, CV_8UC1);
    for (int r = 0; r < m.rows; ++r)
      for (int c = 0; c < m.cols; ++c) m.at<uint8_t>(r, c) = static_cast<uint8_t>((r * 7 + c * 3 + i * 11 + cam * 101) % 256);
    return m;
  }
  bool next(DatasetEvent* e) override {
    while (ii_ < imu_.size() || fi_ < frames_.size()) {
      if (ii_ < imu_.size() && (fi_ >= frames_.size() || imu_[ii_].imu.t <= frames_[fi_].frame.t)) {
        *e = imu_[ii_++];
        return true;
      }
      *e = frames_[fi_++];
      return true;
    }
    return false;
  }
  const RigCalibration& calibration() const override { return rig_; }
  size_t numFrames() const override { return frames_.size(); }
  std::optional<std::string> groundTruthPath() const override { return std::nullopt; }
  std::vector<std::string> warnings() const override { return {}; }
  std::string name() const override { return "memory"; }
  std::vector<GroundTruthState> truth;
  std::vector<DatasetEvent> imu_, frames_;

 private:
  RigCalibration rig_;
  size_t ii_ = 0, fi_ = 0;
};

// ------------------------------------------------------------------ real fixture bags

TEST(Rosbag, ListsTopicsOfEveryFixtureCompression) {
  REQUIRE_ROSBAG();
  const auto serpent = listBagTopics(kSerpent);  // uncompressed
  ASSERT_EQ(serpent.size(), 1u);
  EXPECT_EQ(serpent[0].topic, "/imu");
  EXPECT_EQ(serpent[0].type, "sensor_msgs/Imu");
  EXPECT_EQ(serpent[0].messages, 10u);
  const auto bz2 = listBagTopics(kBz2);
  ASSERT_EQ(bz2.size(), 2u);
  EXPECT_EQ(bz2[0].topic, "/imu/data");
  EXPECT_EQ(bz2[0].messages, 3061u);
  EXPECT_EQ(bz2[1].type, "nav_msgs/Odometry");
  EXPECT_EQ(bz2[1].messages, 3060u);
  size_t lz4_topics = 0;
  for (const auto& t : listBagTopics(kLz4)) lz4_topics += t.messages > 0;
  EXPECT_EQ(lz4_topics, 9u);  // turtlesim, tf, rosout; read through an LZ4-frame chunk
}

TEST(Rosbag, ReadsImuHeaderStampsUncompressedAndBz2) {
  REQUIRE_ROSBAG();
  const auto imu = readBagImu(kSerpent, "/imu");
  ASSERT_EQ(imu.size(), 10u);
  // Header stamps (not record times): first 1647924262.087075396 s, about 100 Hz.
  EXPECT_EQ(imu.front().t, 1647924262087075396LL);
  EXPECT_NEAR(nsToSec(imu.back().t - imu.front().t) / 9.0, 0.01, 0.002);
  EXPECT_NEAR(imu.front().accel.z(), -9.76968, 1e-4);  // this IMU's z axis points down
  const auto imu2 = readBagImu(kBz2, "/imu/data");
  ASSERT_EQ(imu2.size(), 3061u);
  EXPECT_NEAR(nsToSec(imu2.front().t), 47.58, 1e-6);
  EXPECT_NEAR(nsToSec(imu2.back().t), 108.78, 0.05);
  EXPECT_NEAR(imu2.front().accel.z(), 9.70383, 1e-4);
  const auto odom = readBagPoses(kBz2, "/jackal_velocity_controller/odom");
  EXPECT_EQ(odom.size(), 3060u);
  EXPECT_TRUE(odom.back().T_w_b.translation().allFinite());
  EXPECT_NEAR(odom.back().T_w_b.rotation().determinant(), 1.0, 1e-9);
}

TEST(Rosbag, DecodesTheRgb8FixtureImage) {
  REQUIRE_ROSBAG();
  const auto images = readBagImages(kRgb, "/image");
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].encoding, "rgb8");
  EXPECT_EQ(images[0].gray.type(), CV_8UC1);
  EXPECT_EQ(images[0].gray.cols, 360);
  EXPECT_EQ(images[0].gray.rows, 240);
  // The CompressedImage topic decodes through cv::imdecode.
  const auto compressed = readBagImages(kRgb, "/compressedimage");
  ASSERT_EQ(compressed.size(), 1u);
  EXPECT_GT(compressed[0].gray.total(), 0u);
}

TEST(Rosbag, ReaderNamesMissingTopicsAndWrongTypes) {
  REQUIRE_ROSBAG();
  RosbagReaderOptions o;  // VIODE topics: none of them in this bag
  const std::string e = errorOf([&] { RosbagReader r(kBz2, smallRig(64, 48), o); });
  EXPECT_TRUE(has(e, kBz2)) << e;
  EXPECT_TRUE(has(e, "no topic '/cam0/image_raw'")) << e;
  EXPECT_TRUE(has(e, "dataset.cam0_topic")) << e;
  EXPECT_TRUE(has(e, "/imu/data [sensor_msgs/Imu, 3061]")) << e;  // lists what is there
  o.cam0_topic = "/imu/data";
  const std::string e2 = errorOf([&] { RosbagReader r(kBz2, smallRig(64, 48), o); });
  EXPECT_TRUE(has(e2, "is sensor_msgs/Imu, expected sensor_msgs/Image")) << e2;
  EXPECT_TRUE(has(errorOf([&] { readBagImu(kBz2, "/jackal_velocity_controller/odom"); }),
                  "expected sensor_msgs/Imu"));
  EXPECT_TRUE(has(errorOf([&] { readBagPoses(kBz2, "/imu/data"); }), "not nav_msgs/Odometry"));
}

// ------------------------------------------------------------------ round trip

class RosbagRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(RosbagRoundTrip, WriteThenReadGivesTheSameSequence) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("rt_" + GetParam());
  const std::string bag = (dir / "seq.bag").string();
  MemoryDataset src(12);
  RosbagWriteOptions w;
  w.compression = GetParam();
  EXPECT_EQ(writeRosbag(bag, src, src.truth, w), 12u);

  RosbagReader r(bag, smallRig(64, 48));
  EXPECT_EQ(r.numFrames(), 12u);
  EXPECT_NEAR(r.imuRateHz(), 200.0, 1e-6);
  EXPECT_NEAR(r.cameraRateHz(), 20.0, 1e-6);
  EXPECT_NEAR(r.calibration().imu.rate_hz, 200.0, 1e-6);
  EXPECT_NEAR(r.calibration().stereo.rate_hz(), 20.0, 1e-6);
  ASSERT_TRUE(r.groundTruthPath());
  EXPECT_TRUE(fs::exists(*r.groundTruthPath()));
  ASSERT_EQ(r.groundTruth().size(), 12u);
  for (size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(r.groundTruth()[i].t, src.truth[i].t);
    EXPECT_LT((r.groundTruth()[i].T_w_b.matrix() - src.truth[i].T_w_b.matrix()).norm(), 1e-12);
  }
  // Same events in the same order; header stamps exactly (record times are 4 ms later).
  MemoryDataset ref(12);
  DatasetEvent a, b;
  size_t frames = 0, imu = 0;
  TimeNs last = 0;
  while (r.next(&a)) {
    if (a.type == DatasetEvent::Type::kImu) {
      // The reader starts at the last sample at or before the first frame.
      do ASSERT_TRUE(ref.next(&b)); while (b.type == DatasetEvent::Type::kImu && b.imu.t < a.imu.t);
      ASSERT_EQ(b.type, DatasetEvent::Type::kImu);
      EXPECT_EQ(a.imu.t, b.imu.t);
      EXPECT_EQ(a.imu.gyro, b.imu.gyro);
      EXPECT_EQ(a.imu.accel, b.imu.accel);
      EXPECT_GE(a.imu.t, last);
      last = a.imu.t;
      ++imu;
    } else {
      ASSERT_TRUE(ref.next(&b));
      ASSERT_EQ(b.type, DatasetEvent::Type::kFrame);
      EXPECT_EQ(a.frame.t, b.frame.t);
      EXPECT_EQ(a.frame.index, b.frame.index);
      EXPECT_EQ(cv::norm(a.frame.left, b.frame.left, cv::NORM_INF), 0.0);  // bgr8 gray: exact
      EXPECT_EQ(cv::norm(a.frame.right, b.frame.right, cv::NORM_INF), 0.0);
      EXPECT_GE(a.frame.t, last);
      last = a.frame.t;
      ++frames;
    }
  }
  EXPECT_EQ(frames, 12u);
  // From the sample at the first frame (t0) to the first one after the last frame
  // (t0 + 555 ms) at 5 ms: 112.
  EXPECT_EQ(imu, 112u);
  const std::string gt = *r.groundTruthPath();
  { RosbagReader gone(bag, smallRig(64, 48)); }
  EXPECT_TRUE(fs::exists(gt));  // another reader's file is untouched
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Compression, RosbagRoundTrip, ::testing::Values("none", "bz2", "lz4"));

TEST(Rosbag, EncodingsMono8Rgb8Mono16AndUnsupported) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("enc");
  for (const std::string enc : {"mono8", "rgb8", "mono16"}) {
    MemoryDataset src(3);
    RosbagWriteOptions w;
    w.image_encoding = enc;
    const std::string bag = (dir / (enc + ".bag")).string();
    writeRosbag(bag, src, {}, w);
    const auto imgs = readBagImages(bag, "/cam1/image_raw");
    ASSERT_EQ(imgs.size(), 3u) << enc;
    EXPECT_EQ(imgs[2].encoding, enc);
    // mono16 is written as v * 257 and read back as v >> 8: exact.
    EXPECT_EQ(cv::norm(imgs[2].gray, MemoryDataset::pattern(2, 1), cv::NORM_INF), 0.0) << enc;
    RosbagReader r(bag, smallRig(64, 48));
    EXPECT_TRUE(r.warnings().empty() || has(r.warnings()[0], "ground-truth")) << r.warnings()[0];
  }
  MemoryDataset src(3);
  RosbagWriteOptions w;
  w.image_encoding = "mono8";
  w.encoding_label = "yuv422";
  const std::string bag = (dir / "yuv.bag").string();
  writeRosbag(bag, src, {}, w);
  RosbagReader r(bag, smallRig(64, 48));
  DatasetEvent e;
  const std::string err = errorOf([&] { while (r.next(&e)) {} });
  EXPECT_TRUE(has(err, "/cam0/image_raw: encoding 'yuv422' is not supported")) << err;
  fs::remove_all(dir);
}

// Like the test above, each bad-input case writes its own small bag and reads it to the error:
// the setup lines repeat (the duplicates tool pairs them) so that each case reads on its own.
TEST(Rosbag, ImageSizeMustMatchCalibration) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("size");
  MemoryDataset src(2);
  const std::string bag = (dir / "s.bag").string();
  writeRosbag(bag, src, src.truth);
  RosbagReader r(bag, smallRig(752, 480));
  DatasetEvent e;
  const std::string err = errorOf([&] { while (r.next(&e)) {} });
  EXPECT_TRUE(has(err, "image is 64x48 but the calibration of cam0 is 752x480")) << err;
  fs::remove_all(dir);
}

TEST(Rosbag, CustomTopicsAndMissingGroundTruthTopic) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("topics");
  MemoryDataset src(4);
  RosbagWriteOptions w;
  w.cam0_topic = "/stereo/left/image_raw";
  w.cam1_topic = "/stereo/right/image_raw";
  w.imu_topic = "/imu/data_raw";
  w.gt_topic = "/vrpn_client/pose";
  const std::string bag = (dir / "t.bag").string();
  writeRosbag(bag, src, src.truth, w);
  RosbagReaderOptions o;
  o.cam0_topic = w.cam0_topic;
  o.cam1_topic = w.cam1_topic;
  o.imu_topic = w.imu_topic;
  RosbagReader no_gt(bag, smallRig(64, 48), o);  // default /odometry is absent: a warning
  EXPECT_FALSE(no_gt.groundTruthPath());
  ASSERT_EQ(no_gt.warnings().size(), 1u);
  EXPECT_TRUE(has(no_gt.warnings()[0], "no ground-truth topic '/odometry'")) << no_gt.warnings()[0];
  o.gt_topic = w.gt_topic;
  o.max_frames = 3;
  RosbagReader r(bag, smallRig(64, 48), o);
  EXPECT_EQ(r.groundTruth().size(), 4u);
  EXPECT_EQ(r.numFrames(), 3u);
  DatasetEvent e;
  size_t frames = 0;
  while (r.next(&e)) frames += e.type == DatasetEvent::Type::kFrame;
  EXPECT_EQ(frames, 3u);
  fs::remove_all(dir);
}

// ------------------------------------------------------------------ broken files

TEST(Rosbag, MissingNotABagAndEmptyFiles) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("notbag");
  EXPECT_TRUE(has(errorOf([&] { listBagTopics((dir / "nope.bag").string()); }), "no such bag file"));
  const std::string text = (dir / "text.bag").string();
  std::ofstream(text) << "#timestamp [ns],filename\n1,a.png\n";
  EXPECT_TRUE(has(errorOf([&] { listBagTopics(text); }), "not a readable ROS 1 bag"));
  const std::string empty = (dir / "empty.bag").string();
  std::ofstream(empty).close();
  EXPECT_TRUE(has(errorOf([&] { RosbagReader r(empty, smallRig(64, 48)); }), "not a readable ROS 1 bag"));
  // A ROS 2 / version 1.2 magic line.
  const std::string v12 = (dir / "v12.bag").string();
  std::ofstream(v12) << "#ROSBAG V1.2\n" << std::string(5000, '\0');
  EXPECT_TRUE(has(errorOf([&] { listBagTopics(v12); }), v12));
  fs::remove_all(dir);
}

// ROS bags carry no checksums: bytes overwritten inside image data read as other pixels. What
// breaks the record structure (lengths, headers, compressed streams) must fail with the
// file's name. Every prefix length of a bag (truncated downloads) and bytes overwritten in its chunks
// either read or fail with a message naming the file: never a crash or a hang.
void expectCleanFailureOrRead(const std::string& bag, const RigCalibration& rig, int* failures) {
  try {
    RosbagReader r(bag, rig);
    DatasetEvent e;
    size_t n = 0;
    while (r.next(&e) && n < 100000) ++n;
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), bag)) << e.what();
    ++*failures;
  }
}

TEST(Rosbag, TruncatedBagsFailCleanly) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("trunc");
  for (const std::string comp : {"none", "bz2", "lz4"}) {
    MemoryDataset src(6);
    RosbagWriteOptions w;
    w.compression = comp;
    const std::string full = (dir / ("full_" + comp + ".bag")).string();
    writeRosbag(full, src, src.truth, w);
    std::ifstream in(full, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    int failures = 0, tries = 0;
    for (size_t len : {size_t(0), size_t(5), size_t(13), size_t(100), size_t(4200), bytes.size() / 3,
                       bytes.size() / 2, bytes.size() - 200, bytes.size() - 1}) {
      const std::string cut = (dir / ("cut_" + comp + ".bag")).string();
      std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(len));
      expectCleanFailureOrRead(cut, smallRig(64, 48), &failures);
      ++tries;
    }
    // Without its index at the end a bag cannot be opened: every cut fails, with the name.
    EXPECT_EQ(failures, tries) << comp;
  }
  // The real bz2 fixture, cut in half.
  std::ifstream in(kBz2, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = (dir / "test2_half.bag").string();
  std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  EXPECT_TRUE(has(errorOf([&] { readBagImu(cut, "/imu/data"); }), cut));
  fs::remove_all(dir);
}

TEST(Rosbag, CorruptedChunksFailCleanlyOrAreSkipped) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("corrupt");
  for (const std::string comp : {"none", "bz2", "lz4"}) {
    MemoryDataset src(6);
    RosbagWriteOptions w;
    w.compression = comp;
    const std::string full = (dir / ("full_" + comp + ".bag")).string();
    writeRosbag(full, src, src.truth, w);
    std::ifstream in(full, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    int failures = 0;
    // Overwrite 64 bytes at spread offsets past the bag header (the chunk data and index).
    for (int k = 1; k <= 12; ++k) {
      std::string bad = bytes;
      const size_t at = 4200 + (bytes.size() - 4300) * k / 13;
      for (size_t i = at; i < at + 64 && i < bad.size(); ++i) bad[i] = static_cast<char>(0xA5 ^ i);
      const std::string path = (dir / ("bad_" + comp + ".bag")).string();
      std::ofstream(path, std::ios::binary).write(bad.data(), static_cast<std::streamsize>(bad.size()));
      expectCleanFailureOrRead(path, smallRig(64, 48), &failures);
    }
    std::printf("[ info ] %s: %d of 12 corrupted copies rejected with a message, the rest read\n",
                comp.c_str(), failures);
  }
  fs::remove_all(dir);
}

// An image record whose data length field claims 0x7fffffff bytes (a corrupt bag): found
// from the record's own size before anything is deserialized (no 2 GB allocation), skipped
// with a warning naming the topic by the reader, an error naming the bag for readBagImages.
TEST(Rosbag, ImageRecordClaimingMoreDataThanItHoldsIsRejectedBeforeAllocating) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("claim");
  MemoryDataset src(4);
  RosbagWriteOptions w;
  w.image_encoding = "mono8";
  const std::string full = (dir / "full.bag").string();
  writeRosbag(full, src, src.truth, w);
  std::ifstream in(full, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // mono8, is_bigendian 0, step 64, data length 64 * 48: the first image record's tail.
  std::string pattern = std::string("mono8") + '\0';
  for (uint32_t v : {64u, 64u * 48u}) pattern.append(reinterpret_cast<const char*>(&v), 4);
  const size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos);
  const uint32_t huge = 0x7fffffffu;
  bytes.replace(at + pattern.size() - 4, 4, reinterpret_cast<const char*>(&huge), 4);
  const std::string bad = (dir / "claims.bag").string();
  std::ofstream(bad, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  RosbagReader r(bad, smallRig(64, 48));
  DatasetEvent e;
  int frames = 0;
  while (r.next(&e)) frames += e.type == DatasetEvent::Type::kFrame;
  EXPECT_EQ(frames, 3);  // the damaged pair is skipped
  std::string all;
  for (const auto& x : r.warnings()) all += x + "\n";
  EXPECT_TRUE(has(all, "/cam0/image_raw: undecodable images, skipped")) << all;
  EXPECT_TRUE(has(all, "data claims 2147483647 bytes but the record holds 3072")) << all;
  const std::string err = errorOf([&] { readBagImages(bad, "/cam0/image_raw"); });
  EXPECT_TRUE(has(err, bad + ": /cam0/image_raw: data claims 2147483647 bytes")) << err;
  fs::remove_all(dir);
}


// Lengths and positions of the bag's own records, checked before rosbag_storage opens it
// (found by fuzz_rosbag: a 13 KB bag whose connection record claimed a 2.3 GB header made the
// library allocate 2.3 GB): a record length past the end of the file, and an index position
// or chunk position that is not a record start, fail with the file and the byte offset.
TEST(Rosbag, RecordLengthsAndIndexPositionsAreCheckedBeforeOpening) {
  REQUIRE_ROSBAG();
  const fs::path dir = tempDir("records");
  MemoryDataset src(3);
  const std::string full = (dir / "full.bag").string();
  writeRosbag(full, src, src.truth, RosbagWriteOptions{});
  std::ifstream in(full, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto u32at = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  const auto write = [&](const std::string& name, const std::string& b) {
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    return p;
  };
  // The record after the bag header record: its header length made huge.
  const size_t second = 13 + 4 + u32at(13) + 4 + u32at(13 + 4 + u32at(13));
  std::string huge = bytes;
  const uint32_t claim = 0x8A000000u;
  huge.replace(second, 4, reinterpret_cast<const char*>(&claim), 4);
  const std::string p1 = write("huge.bag", huge);
  const std::string e1 = errorOf([&] { listBagTopics(p1); });
  EXPECT_TRUE(has(e1, p1 + ": not a readable ROS 1 bag (record at byte " + std::to_string(second) +
                          ": its header claims 2315255808 bytes")) << e1;
  // index_pos pointing into the middle of a record.
  const size_t f = bytes.find("index_pos=");
  ASSERT_NE(f, std::string::npos);
  std::string moved = bytes;
  const uint64_t inside = second + 2;
  moved.replace(f + 10, 8, reinterpret_cast<const char*>(&inside), 8);
  const std::string p2 = write("moved.bag", moved);
  const std::string e2 = errorOf([&] { RosbagReader r(p2, smallRig(64, 48)); });
  EXPECT_TRUE(has(e2, "points to byte " + std::to_string(inside) + ", where no record starts")) << e2;
  // chunk_pos of a chunk info record likewise.
  const size_t c = bytes.rfind("chunk_pos=");
  ASSERT_NE(c, std::string::npos);
  std::string chunk = bytes;
  chunk.replace(c + 10, 8, reinterpret_cast<const char*>(&inside), 8);
  const std::string p3 = write("chunk.bag", chunk);
  EXPECT_TRUE(has(errorOf([&] { listBagTopics(p3); }), "where no record starts"));
  // The library takes any "#ROS<word> V2.0" first line for a 2.0 bag: so does the check.
  std::string misspelt = huge;
  misspelt.replace(0, 13, "#ROSBGA V2.0\n");
  const std::string p4 = write("misspelt.bag", misspelt);
  EXPECT_TRUE(has(errorOf([&] { listBagTopics(p4); }), "its header claims 2315255808 bytes"));
  // The intact bag still opens.
  EXPECT_FALSE(listBagTopics(full).empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gvio
