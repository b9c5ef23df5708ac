#include "gvio/io/euroc_reader.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

namespace gvio {
namespace {

namespace fs = std::filesystem;

const std::string kFixture = std::string(GVIO_SHARED_DIR) + "/fixtures/euroc/V1_01_static95";
constexpr TimeNs kFirstFrame = 1403715273262142976LL;
constexpr TimeNs kLastFrame = 1403715277962142976LL;

bool contains(const std::vector<std::string>& v, const std::string& needle,
              size_t* count = nullptr) {
  for (const std::string& s : v) {
    if (s.find(needle) != std::string::npos) {
      if (count) *count = std::stoul(s.substr(s.rfind(": ", s.find(" (first")) + 2));
      return true;
    }
  }
  return false;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Everything the reader yields, in order.
struct Drained {
  std::vector<DatasetEvent> events;
  size_t frames = 0, imu = 0;
};
Drained drain(DatasetReader& r) {
  Drained d;
  DatasetEvent e;
  while (r.next(&e)) {
    (e.type == DatasetEvent::Type::kFrame ? d.frames : d.imu)++;
    d.events.push_back(e);
  }
  return d;
}

// A small EuRoC dataset in a temp dir: real calibration and real fixture images (copied at
// test time), `n` frames at 20 Hz, 200 Hz IMU covering them. Tests break one thing each.
class MiniDataset {
 public:
  explicit MiniDataset(int n = 4) {
    root = fs::temp_directory_path() /
           ("gvio_io_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root);
    mav0 = root / "mav0";
    const fs::path src = fs::path(kFixture) / "mav0";
    for (const char* d : {"cam0", "cam1", "imu0"}) {
      fs::create_directories(mav0 / d);
      fs::copy_file(src / d / "sensor.yaml", mav0 / d / "sensor.yaml");
    }
    for (int c = 0; c < 2; ++c) {
      const std::string cam = "cam" + std::to_string(c);
      fs::create_directories(mav0 / cam / "data");
      for (int k = 0; k < n; ++k) {
        const TimeNs t = t0 + k * 50000000LL;
        const std::string name = std::to_string(t) + ".png";
        const char* src_name = k % 2 ? "1403715273312143104.png" : "1403715273262142976.png";
        fs::copy_file(src / cam / "data" / src_name, mav0 / cam / "data" / name);
        cam_rows[c].push_back(std::to_string(t) + "," + name);
      }
    }
    for (TimeNs t = t0 - 20000000LL; t <= t0 + n * 50000000LL; t += 5000000LL) {
      imu_rows.push_back(std::to_string(t) + ",0.01,0.02,0.03,9.8,0.1,-0.2");
    }
  }
  ~MiniDataset() { fs::remove_all(root); }

  void write() const {
    for (int c = 0; c < 2; ++c) {
      std::ofstream f(mav0 / ("cam" + std::to_string(c)) / "data.csv");
      f << cam_header << "\r\n";  // EuRoC's own files have CRLF endings
      for (const auto& r : cam_rows[c]) f << r << "\r\n";
    }
    std::ofstream f(mav0 / "imu0" / "data.csv");
    f << imu_header << "\n";
    for (const auto& r : imu_rows) f << r << "\n";
  }
  fs::path image(int cam, int k) const {
    return mav0 / ("cam" + std::to_string(cam)) / "data" /
           (std::to_string(t0 + k * 50000000LL) + ".png");
  }

  const TimeNs t0 = 1000000000000LL;
  fs::path root, mav0;
  std::vector<std::string> cam_rows[2];
  std::vector<std::string> imu_rows;
  std::string cam_header = "#timestamp [ns],filename";
  std::string imu_header =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
};

// ---- the real fixture ----

TEST(EurocReaderFixture, CountsCalibrationAndWarnings) {
  EurocReader r(kFixture);
  EXPECT_EQ(r.name(), "V1_01_static95");
  EXPECT_EQ(r.numFrames(), 95u);
  EXPECT_EQ(r.numImuSamples(), 29120u);  // whole 145.6 s sequence at 200 Hz
  ASSERT_TRUE(r.groundTruthPath().has_value());
  EXPECT_TRUE(fs::is_regular_file(*r.groundTruthPath()));
  size_t n = 0;
  // cam1/data.csv lists 4 rows at the end whose images are not shipped.
  EXPECT_TRUE(contains(r.warnings(), "cam1/data.csv: rows whose image file does not exist", &n));
  EXPECT_EQ(n, 4u);
  EXPECT_EQ(r.warnings().size(), 1u);
  const auto& st = r.calibration().stereo;
  EXPECT_EQ(st.camera(0).width(), 752);
  EXPECT_EQ(st.camera(0).height(), 480);
  EXPECT_NEAR(st.camera(0).params()[0], 458.654, 1e-9);
  EXPECT_NEAR(st.camera(1).params()[2], 379.999, 1e-9);
  EXPECT_NEAR(st.baseline(), 0.110, 0.001);  // EuRoC's ~11 cm stereo baseline
  EXPECT_NEAR(r.calibration().imu.gyro_noise_density, 1.6968e-04, 1e-12);
  EXPECT_NEAR(r.calibration().imu.accel_noise_density, 2.0e-3, 1e-12);
  const auto t = r.frameTimes();
  EXPECT_EQ(t.front(), kFirstFrame);
  EXPECT_EQ(t.back(), kLastFrame);
}

TEST(EurocReaderFixture, EventsInTimeOrderWithImuBeforeEachFrame) {
  EurocReader r(kFixture);
  const Drained d = drain(r);
  EXPECT_EQ(d.frames, 95u);
  // The first sample (at the first frame) through the first one after the last frame.
  EXPECT_EQ(d.imu, 942u);
  TimeNs last = 0;
  int expect_index = 0;
  TimeNs last_frame_t = -1;
  for (size_t i = 0; i < d.events.size(); ++i) {
    const DatasetEvent& e = d.events[i];
    const TimeNs t = e.type == DatasetEvent::Type::kImu ? e.imu.t : e.frame.t;
    EXPECT_GE(t, last);
    last = t;
    if (e.type == DatasetEvent::Type::kFrame) {
      EXPECT_EQ(e.frame.index, expect_index++);
      EXPECT_EQ(e.frame.left.type(), CV_8UC1);
      EXPECT_EQ(e.frame.right.type(), CV_8UC1);
      EXPECT_EQ(e.frame.left.cols, 752);
      EXPECT_EQ(e.frame.right.rows, 480);
      last_frame_t = e.frame.t;
    } else if (last_frame_t >= 0 && i + 1 < d.events.size()) {
      EXPECT_GT(e.imu.t, last_frame_t);  // samples at or before a frame come before it
    }
  }
  ASSERT_EQ(d.events.front().type, DatasetEvent::Type::kImu);
  EXPECT_EQ(d.events.front().imu.t, kFirstFrame);
  EXPECT_NEAR(d.events.front().imu.gyro.x(), -0.0020943951023931952, 1e-15);
  EXPECT_NEAR(d.events.front().imu.accel.x(), 9.0874956666666655, 1e-12);
  EXPECT_EQ(d.events[1].type, DatasetEvent::Type::kFrame);
  EXPECT_EQ(d.events[1].frame.t, kFirstFrame);
  EXPECT_EQ(d.events.back().type, DatasetEvent::Type::kImu);
  EXPECT_EQ(d.events.back().imu.t, 1403715277967142912LL);
  // Real images, not blank ones.
  EXPECT_GT(cv::mean(d.events[1].frame.left)[0], 20.0);
}

TEST(EurocReaderFixture, AcceptsTheMav0FolderItself) {
  EurocReader r(kFixture + "/mav0");
  EXPECT_EQ(r.name(), "V1_01_static95");
  EXPECT_EQ(r.numFrames(), 95u);
}

TEST(EurocReaderFixture, StartOffsetAndMaxFrames) {
  EurocReaderOptions opt;
  opt.start_offset_s = 1.0;
  opt.max_frames = 10;
  opt.imu_lead_s = 0.1;
  EurocReader r(kFixture, opt);
  ASSERT_EQ(r.numFrames(), 10u);
  const auto t = r.frameTimes();
  EXPECT_EQ(t.front(), kFirstFrame + 1000000000LL);  // frame 20: the stamps sit on a 50 ms grid
  const Drained d = drain(r);
  EXPECT_EQ(d.frames, 10u);
  for (const auto& e : d.events) {
    if (e.type == DatasetEvent::Type::kFrame) {
      EXPECT_EQ(e.frame.index, 20);  // dataset-wide index of the first kept frame
      break;
    }
  }
  EXPECT_LE(d.events.front().imu.t, t.front() - 100000000LL);
  EXPECT_GT(d.events.front().imu.t, t.front() - 100000000LL - 5000000LL);
}

// ---- broken inputs, one case each ----

TEST(EurocReaderBroken, MissingFolder) {
  const std::string msg = errorOf([] { EurocReader r("/nonexistent/gvio_dataset"); });
  EXPECT_NE(msg.find("/nonexistent/gvio_dataset"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, NotAnAslFolder) {
  MiniDataset ds;
  ds.write();
  const std::string msg = errorOf([&] { EurocReader r((ds.mav0 / "imu0").string()); });
  EXPECT_NE(msg.find("not an EuRoC/ASL dataset"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, MissingImuFolder) {
  MiniDataset ds;
  ds.write();
  fs::remove_all(ds.mav0 / "imu0");
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("imu0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing folder"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, MissingCameraCsv) {
  MiniDataset ds;
  ds.write();
  fs::remove(ds.mav0 / "cam1" / "data.csv");
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("cam1/data.csv: missing file"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, MissingSensorYaml) {
  MiniDataset ds;
  ds.write();
  fs::remove(ds.mav0 / "cam0" / "sensor.yaml");
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("cam0/sensor.yaml"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, MissingImageFileIsSkippedWithWarning) {
  MiniDataset ds(5);
  ds.write();
  fs::remove(ds.image(0, 2));
  EurocReader r(ds.root.string());
  EXPECT_EQ(r.numFrames(), 4u);
  size_t n = 0;
  EXPECT_TRUE(contains(r.warnings(), "cam0/data.csv: rows whose image file does not exist", &n));
  EXPECT_EQ(n, 1u);
  // Its cam1 partner is now unpaired, and said so.
  EXPECT_TRUE(contains(r.warnings(), "cam1/data.csv: rows without a cam0 image", &n));
  EXPECT_EQ(n, 1u);
}

TEST(EurocReaderBroken, UnreadableImageIsReadLazilyAndSkipped) {
  MiniDataset ds(4);
  ds.write();
  EurocReader r(ds.root.string());
  ASSERT_EQ(r.numFrames(), 4u);
  // Corrupt an image after construction: the reader only opens it when the frame is due.
  std::ofstream(ds.image(1, 1), std::ios::trunc) << "not a png";
  const Drained d = drain(r);
  EXPECT_EQ(d.frames, 3u);
  size_t n = 0;
  EXPECT_TRUE(contains(r.warnings(), "cam1: unreadable images, frame skipped", &n));
  EXPECT_EQ(n, 1u);
}

TEST(EurocReaderBroken, WronglySizedImageStops) {
  MiniDataset ds(3);
  ds.write();
  cv::imwrite(ds.image(0, 1).string(), cv::Mat(240, 376, CV_8UC1, cv::Scalar(7)));
  EurocReader r(ds.root.string());
  const std::string msg = errorOf([&] { drain(r); });
  EXPECT_NE(msg.find(ds.image(0, 1).string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("376x240"), std::string::npos) << msg;
  EXPECT_NE(msg.find("752x480"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, DecreasingCameraTimestampIsSkipped) {
  MiniDataset ds(4);
  std::swap(ds.cam_rows[0][1], ds.cam_rows[0][2]);
  ds.write();
  EurocReader r(ds.root.string());
  size_t n = 0;
  EXPECT_TRUE(contains(r.warnings(), "cam0/data.csv: rows with a duplicate or decreasing", &n));
  EXPECT_EQ(n, 1u);
  EXPECT_EQ(r.numFrames(), 3u);
  const auto t = r.frameTimes();
  EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
}

TEST(EurocReaderBroken, DuplicateImuTimestampIsSkipped) {
  MiniDataset ds(3);
  const size_t n_imu = ds.imu_rows.size();
  ds.imu_rows.insert(ds.imu_rows.begin() + 5, ds.imu_rows[4]);
  ds.write();
  EurocReader r(ds.root.string());
  EXPECT_EQ(r.numImuSamples(), n_imu);
  size_t n = 0;
  EXPECT_TRUE(contains(r.warnings(), "imu0/data.csv: samples with a duplicate or decreasing", &n));
  EXPECT_EQ(n, 1u);
}

TEST(EurocReaderBroken, DecreasingImuTimestampIsSkipped) {
  MiniDataset ds(3);
  const size_t n_imu = ds.imu_rows.size();
  ds.imu_rows.insert(ds.imu_rows.begin() + 8, ds.imu_rows[2]);
  ds.write();
  EurocReader r(ds.root.string());
  EXPECT_EQ(r.numImuSamples(), n_imu);
  EXPECT_TRUE(contains(r.warnings(), "imu0/data.csv: samples with a duplicate or decreasing"));
}

TEST(EurocReaderBroken, NanImuSampleIsSkipped) {
  MiniDataset ds(3);
  const size_t n_imu = ds.imu_rows.size();
  const std::string t = ds.imu_rows[6].substr(0, ds.imu_rows[6].find(','));
  ds.imu_rows[6] = t + ",0.01,nan,0.03,9.8,0.1,-0.2";
  ds.write();
  EurocReader r(ds.root.string());
  EXPECT_EQ(r.numImuSamples(), n_imu - 1);
  size_t n = 0;
  EXPECT_TRUE(contains(r.warnings(), "imu0/data.csv: samples with NaN/inf values", &n));
  EXPECT_EQ(n, 1u);
  for (const auto& e : drain(r).events) {
    if (e.type == DatasetEvent::Type::kImu) {
      EXPECT_TRUE(e.imu.gyro.allFinite());
    }
  }
}

TEST(EurocReaderBroken, ImplausibleImuSampleIsSkippedWithAWarning) {
  MiniDataset ds(3);
  const size_t n_imu = ds.imu_rows.size();
  for (int row : {5, 9}) {
    const std::string t = ds.imu_rows[row].substr(0, ds.imu_rows[row].find(','));
    ds.imu_rows[row] = t + (row == 5 ? ",1e300,0.02,0.03,9.8,0.1,-0.2" : ",0.01,0.02,0.03,9.8,2e4,-0.2");
  }
  ds.write();
  EurocReader r(ds.root.string());
  EXPECT_EQ(r.numImuSamples(), n_imu - 2);
  size_t n = 0;
  EXPECT_TRUE(contains(r.warnings(), "imu0/data.csv: samples with implausible values", &n));
  EXPECT_EQ(n, 2u);
}

TEST(EurocReaderBroken, NonNumericImuFieldStopsWithFileAndLine) {
  MiniDataset ds(3);
  const std::string t = ds.imu_rows[6].substr(0, ds.imu_rows[6].find(','));
  ds.imu_rows[6] = t + ",0.01,0.02,abc,9.8,0.1,-0.2";
  ds.write();
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("imu0/data.csv:8:"), std::string::npos) << msg;  // header + 7th row
  EXPECT_NE(msg.find("'abc' is not a number"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, NonNumericCameraTimestampStopsWithFileAndLine) {
  MiniDataset ds(3);
  ds.cam_rows[1][1] = "12x4,foo.png";
  ds.write();
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("cam1/data.csv:3:"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, HeaderThatIsNotEurocsStops) {
  MiniDataset ds(3);
  ds.imu_header = "t,gx,gy,gz,ax,ay,az";  // no '#timestamp'
  ds.write();
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("imu0/data.csv:1: header is not EuRoC's"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, CameraHeaderWithWrongColumnsStops) {
  MiniDataset ds(3);
  ds.cam_header = "#timestamp [ns],filename,exposure";
  ds.write();
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("cam0/data.csv:1: header is not EuRoC's"), std::string::npos) << msg;
}

TEST(EurocReaderBroken, UnpairedStereoFrameIsSkipped) {
  MiniDataset ds(4);
  // cam1's third image 5 ms late: outside the default 1 ms pairing tolerance.
  const TimeNs late = ds.t0 + 2 * 50000000LL + 5000000LL;
  const std::string name = std::to_string(late) + ".png";
  fs::rename(ds.image(1, 2), ds.mav0 / "cam1" / "data" / name);
  ds.cam_rows[1][2] = std::to_string(late) + "," + name;
  ds.write();
  EurocReader r(ds.root.string());
  EXPECT_EQ(r.numFrames(), 3u);
  EXPECT_TRUE(contains(r.warnings(), "cam0/data.csv: rows without a cam1 image"));
  EXPECT_TRUE(contains(r.warnings(), "cam1/data.csv: rows without a cam0 image"));
  // A wider tolerance pairs it.
  EurocReaderOptions opt;
  opt.stereo_tolerance_s = 0.01;
  EurocReader wide(ds.root.string(), opt);
  EXPECT_EQ(wide.numFrames(), 4u);
  EXPECT_TRUE(wide.warnings().empty());
}

TEST(EurocReaderBroken, SixteenBitImagesAreShiftedToEightBit) {
  MiniDataset ds(2);
  ds.write();
  const cv::Mat img8 = cv::imread(ds.image(0, 0).string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img8.type(), CV_8UC1);
  cv::Mat img16;
  img8.convertTo(img16, CV_16U, 256.0);
  img16 += cv::Scalar(255);  // low byte set: a rounding conversion would give v+1
  ASSERT_TRUE(cv::imwrite(ds.image(0, 0).string(), img16));
  EurocReader r(ds.root.string());
  DatasetEvent e;
  while (r.next(&e) && e.type != DatasetEvent::Type::kFrame) {
  }
  ASSERT_EQ(e.type, DatasetEvent::Type::kFrame);
  ASSERT_EQ(e.frame.left.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(e.frame.left, img8, cv::NORM_INF), 0.0);
}

TEST(EurocReaderBroken, NoImuSamplesStops) {
  MiniDataset ds(2);
  ds.imu_rows.clear();
  ds.write();
  const std::string msg = errorOf([&] { EurocReader r(ds.root.string()); });
  EXPECT_NE(msg.find("imu0/data.csv: no usable IMU samples"), std::string::npos) << msg;
}

}  // namespace
}  // namespace gvio
