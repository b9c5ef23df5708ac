#include "gvio/io/fourseasons_reader.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "gvio/io/image_io.hpp"
#include "gvio/io/text_util.hpp"

namespace gvio {

namespace fs = std::filesystem;
using text::where;

namespace {

std::atomic<int> g_counter{0};

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

std::vector<std::string> dataLines(const std::string& path, std::vector<size_t>* line_numbers) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open");
  std::vector<std::string> out;
  std::string raw;
  size_t n = 0;
  while (std::getline(in, raw)) {
    ++n;
    const std::string line = text::trim(raw);
    if (line.empty() || line[0] == '#') continue;
    out.push_back(line);
    line_numbers->push_back(n);
  }
  return out;
}

// libartipy's text format: "<Model> fx fy cx cy k1 k2 k3 k4" / "w h" / crop spec / "w h".
std::shared_ptr<const CameraModel> readCalibTxt(const std::string& path) {
  std::vector<size_t> ln;
  const auto lines = dataLines(path, &ln);
  if (lines.size() < 2) fail(path, "expected '<Model> fx fy cx cy k1..k4' and 'width height' lines");
  const auto f = text::splitWhitespace(lines[0]);
  const auto wh = text::splitWhitespace(lines[1]);
  double v[8] = {0};
  if (f.size() < 5 || f.size() > 9) throw std::runtime_error(where(path, ln[0]) + "expected '<Model> fx fy cx cy [k1 k2 k3 k4]'");
  for (size_t i = 1; i < f.size(); ++i)
    if (!text::parseDouble(f[i], &v[i - 1]) || !std::isfinite(v[i - 1]))
      throw std::runtime_error(where(path, ln[0]) + "'" + f[i] + "' is not a number");
  double w = 0, h = 0;
  if (wh.size() != 2 || !text::parseDouble(wh[0], &w) || !text::parseDouble(wh[1], &h))
    throw std::runtime_error(where(path, ln[1]) + "expected 'width height'");
  std::string model = f[0];
  std::transform(model.begin(), model.end(), model.begin(), ::tolower);
  try {
    if (model == "pinhole")
      return makeCamera("pinhole", "radtan", static_cast<int>(w), static_cast<int>(h),
                        {v[0], v[1], v[2], v[3]}, {v[4], v[5], 0, 0});
    if (model == "equidistant" || model == "kannalabrandt")
      return makeCamera("pinhole", "equidistant", static_cast<int>(w), static_cast<int>(h),
                        {v[0], v[1], v[2], v[3]}, {v[4], v[5], v[6], v[7]});
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
  throw std::runtime_error(where(path, ln[0]) + "unknown camera model '" + f[0] + "' (Pinhole or Equidistant)");
}

Mat4 readMatrix4(const std::string& path) {
  std::vector<size_t> ln;
  const auto lines = dataLines(path, &ln);
  std::vector<double> v;
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string l = lines[i];
    std::replace(l.begin(), l.end(), ',', ' ');
    for (const auto& f : text::splitWhitespace(l)) {
      double x;
      if (!text::parseDouble(f, &x) || !std::isfinite(x)) throw std::runtime_error(where(path, ln[i]) + "'" + f + "' is not a number");
      v.push_back(x);
    }
  }
  if (v.size() != 16 && v.size() != 12) fail(path, "expected a 4x4 (or 3x4) matrix, got " + std::to_string(v.size()) + " numbers");
  Mat4 T = Mat4::Identity();
  for (size_t i = 0; i < v.size(); ++i) T(i / 4, i % 4) = v[i];
  const Mat3 R = T.block<3, 3>(0, 0);
  if ((R * R.transpose() - Mat3::Identity()).norm() > 1e-4 || R.determinant() < 0)
    fail(path, "not a rigid transform (rotation not orthonormal)");
  return T;
}

}  // namespace

FourSeasonsReader::FourSeasonsReader(const std::string& recording, const FourSeasonsOptions& options)
    : opt_(options) {
  const fs::path p = fs::path(recording).lexically_normal();
  if (!fs::is_directory(p)) throw std::runtime_error(recording + ": no such 4Seasons recording folder");
  dir_ = (p.filename().empty() ? p.parent_path() : p).string();
  name_ = fs::path(dir_).filename().string();
  image_dir_ = (fs::path(dir_) / (opt_.distorted ? "distorted_images" : "undistorted_images")).string();
  if (!fs::is_regular_file(fs::path(dir_) / "imu.txt"))
    throw std::runtime_error((fs::path(dir_) / "imu.txt").string() + ": missing file (the _imu_gnss.zip download)");
  if (!fs::is_regular_file(fs::path(dir_) / "times.txt") && !fs::is_regular_file(fs::path(image_dir_) / "times.txt"))
    throw std::runtime_error((fs::path(dir_) / "times.txt").string() + ": missing file (frame timestamps)");
  for (const char* cam : {"cam0", "cam1"}) {
    if (!fs::is_directory(fs::path(image_dir_) / cam)) {
      throw std::runtime_error((fs::path(image_dir_) / cam).string() + ": missing folder (" +
                               (opt_.distorted ? "raw images: the distorted_images download, or set "
                                                 "dataset.fourseasons_images: undistorted"
                                               : "the _stereo_images_undistorted.zip download") + ")");
    }
  }
  readCalibration();
  readTimes();
  readImu();
  readGroundTruth();
  if (opt_.max_frames > 0 && frames_.size() > opt_.max_frames) frames_.resize(opt_.max_frames);
  const auto by_t = [](const ImuSample& s, TimeNs t) { return s.t < t; };
  auto first = std::lower_bound(imu_.begin(), imu_.end(), frames_.front().t + 1, by_t);
  if (first != imu_.begin()) --first;
  next_imu_ = static_cast<size_t>(first - imu_.begin());
  auto last = std::lower_bound(imu_.begin(), imu_.end(), frames_.back().t + 1, by_t);
  imu_end_ = std::min(imu_.size(), static_cast<size_t>(last - imu_.begin()) + 1);
  if (imu_.front().t > frames_.front().t) warn("imu.txt: IMU starts after the first frame", std::to_string(imu_.front().t));
}

FourSeasonsReader::~FourSeasonsReader() {
  if (gt_file_) {
    std::error_code ec;
    fs::remove(*gt_file_, ec);
  }
}

void FourSeasonsReader::readCalibration() {
  std::vector<fs::path> candidates;
  if (!opt_.calibration_dir.empty()) {
    candidates.push_back(opt_.calibration_dir);
  } else {
    for (const char* n : {"calibration", "Calibration"}) {
      candidates.push_back(fs::path(dir_) / n);
      candidates.push_back(fs::path(dir_).parent_path() / n);
    }
  }
  for (const auto& c : candidates) {
    if (fs::is_regular_file(c / "camchain.yaml")) {
      calib_dir_ = c.string();
      break;
    }
  }
  if (calib_dir_.empty()) {
    std::string tried;
    for (const auto& c : candidates) tried += (tried.empty() ? "" : ", ") + (c / "camchain.yaml").string();
    throw std::runtime_error(dir_ + ": 4Seasons calibration not found (download calibration.zip and "
                             "unzip it beside the recordings, or set dataset.calibration to the "
                             "folder); tried " + tried);
  }
  const std::string chain = calib_dir_ + "/camchain.yaml";
  const StereoCalibration raw = readKalibrCamchain(chain);
  T_c0_i_ = raw.T_b_c(0).inverse();
  if (opt_.distorted) {
    calib_.stereo = raw;
  } else {
    const auto c0 = readCalibTxt(calib_dir_ + "/undistorted_calib_0.txt");
    const auto c1 = readCalibTxt(calib_dir_ + "/undistorted_calib_1.txt");
    const Mat4 M = readMatrix4(calib_dir_ + "/undistorted_calib_stereo.txt");
    const SE3 T_c1_c0(so3::normalize(M.block<3, 3>(0, 0)), Vec3(M.block<3, 1>(0, 3)));
    const SE3 T_b_c0 = raw.T_b_c(0);
    calib_.stereo = StereoCalibration(c0, c1, T_b_c0, T_b_c0 * T_c1_c0.inverse(), 30.0);
  }
  calib_.imu = opt_.imu;
  calib_.imu.T_b_i = SE3();
}

void FourSeasonsReader::readTimes() {
  // The image download carries its own trimmed times.txt (DM-VIO uses that one); the
  // recording's lists extra frames, which are filtered against the images either way.
  const std::string trimmed = image_dir_ + "/times.txt";
  const std::string path = fs::is_regular_file(trimmed) ? trimmed : dir_ + "/times.txt";
  std::vector<size_t> ln;
  const auto lines = dataLines(path, &ln);
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto f = text::splitWhitespace(lines[i]);
    TimeNs id = 0;
    if (f.empty() || !text::parseInt64(f[0], &id))
      throw std::runtime_error(where(path, ln[i]) + "expected 'frame_id(ns) t(s) exposure(ms)', got '" + lines[i] + "'");
    const std::string stem = f[0] + ".png";
    Frame fr{id, image_dir_ + "/cam0/" + stem, image_dir_ + "/cam1/" + stem};
    if (!frames_.empty() && id <= frames_.back().t) {
      warn("times.txt: rows with a duplicate or decreasing frame id, skipped", "line " + std::to_string(ln[i]));
      continue;
    }
    // times.txt lists more frames than there are images (DM-VIO filters it the same way).
    if (!fs::is_regular_file(fr.left) || !fs::is_regular_file(fr.right)) {
      warn("times.txt: rows without both images, skipped", "line " + std::to_string(ln[i]) + ", " + stem);
      continue;
    }
    frames_.push_back(fr);
  }
  if (frames_.empty()) throw std::runtime_error(path + ": no row has both cam0 and cam1 images in " + image_dir_);
  if (frames_.size() > 1) {
    std::vector<TimeNs> d;
    for (size_t i = 1; i < frames_.size(); ++i) d.push_back(frames_[i].t - frames_[i - 1].t);
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    calib_.stereo = StereoCalibration(calib_.stereo.cameraPtr(0), calib_.stereo.cameraPtr(1), calib_.stereo.T_b_c(0),
                                      calib_.stereo.T_b_c(1), 1e9 / static_cast<double>(d[d.size() / 2]));
  }
}

void FourSeasonsReader::readImu() {
  const std::string path = dir_ + "/imu.txt";
  std::vector<size_t> ln;
  const auto lines = dataLines(path, &ln);
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto f = text::splitWhitespace(lines[i]);
    if (f.size() != 7)
      throw std::runtime_error(where(path, ln[i]) + "expected 7 fields 't(ns) wx wy wz ax ay az', got " + std::to_string(f.size()));
    ImuSample s;
    if (!text::parseInt64(f[0], &s.t)) throw std::runtime_error(where(path, ln[i]) + "timestamp '" + f[0] + "' is not an integer nanosecond count");
    double v[6];
    bool finite = true;
    for (int k = 0; k < 6; ++k) {
      if (!text::parseDouble(f[k + 1], &v[k])) throw std::runtime_error(where(path, ln[i]) + "field " + std::to_string(k + 2) + " '" + f[k + 1] + "' is not a number");
      finite = finite && std::isfinite(v[k]);
    }
    if (!finite) {
      warn("imu.txt: samples with NaN/inf values, skipped", "line " + std::to_string(ln[i]));
      continue;
    }
    if (!imu_.empty() && s.t <= imu_.back().t) {
      warn("imu.txt: samples with a duplicate or decreasing timestamp, skipped", "line " + std::to_string(ln[i]));
      continue;
    }
    s.gyro = Vec3(v[0], v[1], v[2]);
    s.accel = Vec3(v[3], v[4], v[5]);
    imu_.push_back(s);
  }
  if (imu_.size() < 2) throw std::runtime_error(path + ": fewer than 2 usable IMU samples");
  std::vector<TimeNs> d;
  for (size_t i = 1; i < imu_.size(); ++i) d.push_back(imu_[i].t - imu_[i - 1].t);
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  calib_.imu.rate_hz = 1e9 / static_cast<double>(d[d.size() / 2]);
}

void FourSeasonsReader::readGroundTruth() {
  const std::string path = dir_ + "/GNSSPoses.txt";
  if (!fs::is_regular_file(path)) {
    warn("GNSSPoses.txt: missing (the _reference_poses.zip download); no ground truth", "");
    return;
  }
  std::vector<size_t> ln;
  const auto lines = dataLines(path, &ln);
  const SE3 T_c0_i = T_c0_i_;
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto f = text::split(lines[i], ',');
    if (f.size() < 9)
      throw std::runtime_error(where(path, ln[i]) + "expected 't(ns),tx,ty,tz,qx,qy,qz,qw,scale,...', got " +
                               std::to_string(f.size()) + " fields");
    StampedPose p;
    if (!text::parseInt64(f[0], &p.t)) throw std::runtime_error(where(path, ln[i]) + "timestamp '" + f[0] + "' is not an integer nanosecond count");
    double v[8];
    for (int k = 0; k < 8; ++k) {
      if (!text::parseDouble(f[k + 1], &v[k]) || !std::isfinite(v[k]))
        throw std::runtime_error(where(path, ln[i]) + "field " + std::to_string(k + 2) + " '" + f[k + 1] + "' is not a finite number");
    }
    Quat q(v[6], v[3], v[4], v[5]);  // file order qx qy qz qw
    if (q.norm() < 1e-6) throw std::runtime_error(where(path, ln[i]) + "zero quaternion");
    if (!(v[7] > 0)) throw std::runtime_error(where(path, ln[i]) + "scale '" + f[8] + "' must be > 0");
    // camToWorld in the SLAM world, translation made metric by the scale column; then the
    // body (IMU) pose: T_w_i = T_w_c0 T_c0_i.
    const SE3 T_w_c0(q.normalized(), Vec3(v[0], v[1], v[2]) * v[7]);
    p.T_w_b = T_w_c0 * T_c0_i;
    if (!gt_.empty() && p.t <= gt_.back().t) {
      warn("GNSSPoses.txt: rows with a duplicate or decreasing timestamp, skipped", "line " + std::to_string(ln[i]));
      continue;
    }
    gt_.push_back(p);
  }
  if (gt_.empty()) {
    warn("GNSSPoses.txt: no poses; no ground truth", "");
    return;
  }
  const fs::path f = fs::temp_directory_path() /
                     ("gvio_4seasons_gt_" + std::to_string(::getpid()) + "_" + std::to_string(g_counter++) + ".txt");
  writeTumTrajectory(f.string(), gt_, {"4Seasons GNSSPoses.txt of " + dir_ + " in the IMU frame (keyframes only)"});
  gt_file_ = f.string();
}

// The time merge of EurocReader::next (IMU samples up to each frame, then the frame); only the
// frame loading differs, so the few shared lines are left in both readers.
bool FourSeasonsReader::next(DatasetEvent* event) {
  while (true) {
    const bool frames_left = next_frame_ < frames_.size();
    if (next_imu_ < imu_end_ && (!frames_left || imu_[next_imu_].t <= frames_[next_frame_].t)) {
      event->type = DatasetEvent::Type::kImu;
      event->imu = imu_[next_imu_++];
      return true;
    }
    if (!frames_left) return false;
    const Frame& f = frames_[next_frame_];
    const int index = static_cast<int>(next_frame_++);
    cv::Mat img[2];
    bool ok = true;
    for (int i = 0; i < 2; ++i) {
      const std::string& file = i == 0 ? f.left : f.right;
      try {
        img[i] = readGray8(file);
      } catch (const std::exception& e) {
        throw std::runtime_error(file + ": " + e.what());
      }
      if (img[i].empty()) {
        warn("unreadable images, frame skipped", file);
        ok = false;
        break;
      }
      const CameraModel& cam = calib_.stereo.camera(i);
      if (img[i].cols != cam.width() || img[i].rows != cam.height()) {
        throw std::runtime_error(file + ": image is " + std::to_string(img[i].cols) + "x" + std::to_string(img[i].rows) +
                                 " but the calibration of cam" + std::to_string(i) + " is " + std::to_string(cam.width()) +
                                 "x" + std::to_string(cam.height()));
      }
    }
    if (!ok) continue;
    event->type = DatasetEvent::Type::kFrame;
    event->frame.t = f.t;
    event->frame.index = index;
    event->frame.left = img[0];
    event->frame.right = img[1];
    return true;
  }
}

void FourSeasonsReader::warn(const std::string& kind, const std::string& example) {
  warnings_.add(kind, example);
}

std::vector<std::string> FourSeasonsReader::warnings() const { return warnings_.lines(); }

}  // namespace gvio
