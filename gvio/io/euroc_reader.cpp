#include "gvio/io/euroc_reader.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "gvio/io/image_io.hpp"
#include "gvio/io/text_util.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio {

namespace fs = std::filesystem;
using text::where;

namespace {

void requireDir(const fs::path& p, const std::string& what) {
  if (!fs::is_directory(p))
    throw std::runtime_error(p.string() + ": missing folder (" + what + ")");
}

void requireFile(const fs::path& p, const std::string& what) {
  if (!fs::is_regular_file(p))
    throw std::runtime_error(p.string() + ": missing file (" + what + ")");
}

// EuRoC CSVs start with a '#timestamp...' header of a known column count; anything else is
// most likely a different dataset or a file written by another tool, so we stop early
// instead of guessing what the columns mean.
void checkHeader(const std::string& header, size_t columns, const std::string& path,
                 const std::string& expected) {
  const std::string h = text::trim(header);
  const std::vector<std::string> f = text::split(h, ',');
  std::string first = f[0];
  std::transform(first.begin(), first.end(), first.begin(), ::tolower);
  if (h.empty() || h[0] != '#' || first.find("timestamp") == std::string::npos ||
      f.size() != columns) {
    throw std::runtime_error(where(path, 1) + "header is not EuRoC's: expected '" + expected +
                             "' (" + std::to_string(columns) + " columns), got '" + h + "'");
  }
}

std::string relative(const std::string& mav0, const std::string& path) {
  return fs::path(path).lexically_relative(mav0).string();
}

}  // namespace

EurocReader::EurocReader(const std::string& path, const EurocReaderOptions& options)
    : opt_(options) {
  const fs::path p = fs::path(path).lexically_normal();
  if (!fs::is_directory(p)) throw std::runtime_error(path + ": no such dataset folder");
  fs::path base = p.filename().empty() ? p.parent_path() : p;
  if (fs::is_directory(base / "mav0")) {
    mav0_ = (base / "mav0").string();
    name_ = base.filename().string();
  } else if (fs::is_directory(base / "cam0")) {
    mav0_ = base.string();
    name_ = base.parent_path().filename().string();
  } else {
    throw std::runtime_error(path + ": not an EuRoC/ASL dataset (neither mav0/ nor cam0/ inside)");
  }
  for (const char* dir : {"cam0", "cam1", "imu0"}) {
    requireDir(fs::path(mav0_) / dir, "EuRoC layout needs mav0/cam0, mav0/cam1, mav0/imu0");
  }
  for (const char* cam : {"cam0", "cam1"}) {
    requireFile(fs::path(mav0_) / cam / "data.csv", "camera timestamps and image names");
    requireDir(fs::path(mav0_) / cam / "data", "camera images");
  }
  requireFile(fs::path(mav0_) / "imu0" / "data.csv", "IMU samples");
  calib_ = opt_.calibration ? *opt_.calibration : readEurocCalibration(mav0_);
  const fs::path gt = fs::path(mav0_) / "state_groundtruth_estimate0" / "data.csv";
  const fs::path mocap = fs::path(mav0_) / "mocap0" / "data.csv";
  if (fs::is_regular_file(gt)) {
    gt_path_ = gt.string();
  } else if (fs::is_regular_file(mocap)) {
    gt_path_ = mocap.string();
  }

  const std::vector<CamRow> c0 = readCameraCsv(0);
  const std::vector<CamRow> c1 = readCameraCsv(1);
  readImuCsv();
  pairFrames(c0, c1);
  selectFrames();
  if (gt_path_ && *gt_path_ == mocap.string()) reportMocapCoverage();
}

void EurocReader::reportMocapCoverage() {
  // TUM-VI's motion capture sees the rig only inside its room: outside it the ATE can only
  // use the start and end. Count the frames with a mocap pose within 20 ms.
  std::vector<StampedPose> gt;
  try {
    gt = readTrajectory(*gt_path_);
  } catch (const std::exception& e) {
    warn("mocap0/data.csv: unreadable, no ground truth", e.what());
    gt_path_.reset();
    return;
  }
  size_t covered = 0, j = 0;
  for (const Frame& f : frames_) {
    while (j + 1 < gt.size() && gt[j + 1].t <= f.t) ++j;
    const bool near = (!gt.empty() && std::llabs(gt[j].t - f.t) <= 20000000) ||
                      (j + 1 < gt.size() && std::llabs(gt[j + 1].t - f.t) <= 20000000);
    covered += near;
  }
  mocap_coverage_ = frames_.empty() ? 0.0 : static_cast<double>(covered) / frames_.size();
  if (covered < frames_.size()) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "%zu of %zu frames (%.0f%%); the ATE uses only those",
                  covered, frames_.size(), 100.0 * mocap_coverage_);
    warn("mocap0/data.csv: ground truth covers only part of the sequence", buf);
  }
}

std::vector<EurocReader::CamRow> EurocReader::readCameraCsv(int cam) {
  const std::string dir = mav0_ + "/cam" + std::to_string(cam);
  const std::string csv = dir + "/data.csv";
  const std::string short_csv = "cam" + std::to_string(cam) + "/data.csv";
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv + ": cannot open");
  std::string raw;
  if (!std::getline(in, raw)) throw std::runtime_error(csv + ": empty file (no header)");
  checkHeader(raw, 2, csv, "#timestamp [ns],filename");
  std::vector<CamRow> rows;
  size_t line_no = 1;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = text::trim(raw);
    if (line.empty()) continue;
    const std::vector<std::string> f = text::split(line, ',');
    if (f.size() != 2 || f[1].empty()) {
      throw std::runtime_error(where(csv, line_no) +
                               "expected 2 fields 'timestamp,filename', got '" + line + "'");
    }
    CamRow row{0, dir + "/data/" + f[1], line_no};
    if (!text::parseInt64(f[0], &row.t)) {
      throw std::runtime_error(where(csv, line_no) + "timestamp '" + f[0] +
                               "' is not an integer nanosecond count");
    }
    const std::string example = "line " + std::to_string(line_no) + ", " + f[0];
    if (!rows.empty() && row.t <= rows.back().t) {
      warn(short_csv + ": rows with a duplicate or decreasing timestamp, skipped",
           example + " after " + std::to_string(rows.back().t));
      continue;
    }
    if (!fs::is_regular_file(row.file)) {
      warn(short_csv + ": rows whose image file does not exist, skipped",
           "line " + std::to_string(line_no) + ", data/" + f[1]);
      continue;
    }
    rows.push_back(row);
  }
  if (rows.empty()) throw std::runtime_error(csv + ": no usable rows");
  return rows;
}

void EurocReader::readImuCsv() {
  const std::string csv = mav0_ + "/imu0/data.csv";
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv + ": cannot open");
  std::string raw;
  if (!std::getline(in, raw)) throw std::runtime_error(csv + ": empty file (no header)");
  checkHeader(raw, 7, csv, "#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z [m s^-2]");
  size_t line_no = 1;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = text::trim(raw);
    if (line.empty()) continue;
    const std::vector<std::string> f = text::split(line, ',');
    if (f.size() != 7) {
      throw std::runtime_error(where(csv, line_no) + "expected 7 fields (t, w xyz, a xyz), got " +
                               std::to_string(f.size()));
    }
    ImuSample s;
    if (!text::parseInt64(f[0], &s.t)) {
      throw std::runtime_error(where(csv, line_no) + "timestamp '" + f[0] +
                               "' is not an integer nanosecond count");
    }
    double v[6];
    bool finite = true;
    for (int k = 0; k < 6; ++k) {
      if (!text::parseDouble(f[k + 1], &v[k])) {
        throw std::runtime_error(where(csv, line_no) + "field " + std::to_string(k + 2) + " '" +
                                 f[k + 1] + "' is not a number");
      }
      finite = finite && std::isfinite(v[k]);
    }
    const std::string example = "line " + std::to_string(line_no);
    // A NaN sample is a sensor dropout: dropping it leaves a slightly longer interval for
    // the preintegrator, which is safe; feeding it would poison the whole window.
    if (!finite) {
      warn("imu0/data.csv: samples with NaN/inf values, skipped", example);
      continue;
    }
    // Beyond any MEMS range (1e3 rad/s, 1e4 m/s^2 ~ 1000 g): a corrupt or mis-scaled row,
    // treated like a dropout.
    if (!imuPlausible(Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]))) {
      warn("imu0/data.csv: samples with implausible values (|w| > 1000 rad/s or |a| > 10000 "
           "m/s^2), skipped",
           example);
      continue;
    }
    if (!imu_.empty() && s.t <= imu_.back().t) {
      warn("imu0/data.csv: samples with a duplicate or decreasing timestamp, skipped",
           example + ", " + f[0] + " after " + std::to_string(imu_.back().t));
      continue;
    }
    s.gyro = Vec3(v[0], v[1], v[2]);
    s.accel = Vec3(v[3], v[4], v[5]);
    imu_.push_back(s);
  }
  if (imu_.empty()) throw std::runtime_error(csv + ": no usable IMU samples");
}

void EurocReader::pairFrames(const std::vector<CamRow>& c0, const std::vector<CamRow>& c1) {
  const TimeNs tol = secToNs(opt_.stereo_tolerance_s);
  std::vector<bool> used1(c1.size(), false);
  size_t j = 0;
  int index = 0;
  for (const CamRow& r0 : c0) {
    // Both lists are strictly increasing: advance j to the cam1 row nearest to r0.
    while (j + 1 < c1.size() && std::llabs(c1[j + 1].t - r0.t) <= std::llabs(c1[j].t - r0.t)) ++j;
    if (std::llabs(c1[j].t - r0.t) <= tol && !used1[j]) {
      used1[j] = true;
      frames_.push_back({r0.t, index++, r0.file, c1[j].file});
    } else {
      warn("cam0/data.csv: rows without a cam1 image within the stereo tolerance, skipped",
           "line " + std::to_string(r0.line) + ", " + std::to_string(r0.t));
    }
  }
  for (size_t k = 0; k < c1.size(); ++k) {
    if (!used1[k]) {
      warn("cam1/data.csv: rows without a cam0 image within the stereo tolerance, skipped",
           "line " + std::to_string(c1[k].line) + ", " + std::to_string(c1[k].t));
    }
  }
  if (frames_.empty()) {
    throw std::runtime_error(mav0_ + "/cam0/data.csv: no cam0 row has a cam1 row within " +
                             std::to_string(opt_.stereo_tolerance_s) + " s");
  }
}

void EurocReader::selectFrames() {
  const TimeNs t_start = frames_.front().t + secToNs(opt_.start_offset_s);
  frames_.erase(frames_.begin(),
                std::lower_bound(frames_.begin(), frames_.end(), t_start,
                                 [](const Frame& f, TimeNs t) { return f.t < t; }));
  if (opt_.max_frames > 0 && frames_.size() > opt_.max_frames) frames_.resize(opt_.max_frames);
  if (frames_.empty()) {
    throw std::runtime_error(mav0_ + ": no stereo frames after the start offset of " +
                             std::to_string(opt_.start_offset_s) + " s");
  }
  const auto by_t = [](const ImuSample& s, TimeNs t) { return s.t < t; };
  // First yielded sample: the last one at or before (first frame - lead).
  const TimeNs t_imu0 = frames_.front().t - secToNs(opt_.imu_lead_s);
  auto first = std::lower_bound(imu_.begin(), imu_.end(), t_imu0 + 1, by_t);
  if (first != imu_.begin()) --first;
  next_imu_ = static_cast<size_t>(first - imu_.begin());
  // Last yielded sample: the first one after the last frame (closes the last interval).
  auto last = std::lower_bound(imu_.begin(), imu_.end(), frames_.back().t + 1, by_t);
  imu_end_ = std::min(imu_.size(), static_cast<size_t>(last - imu_.begin()) + 1);
  if (imu_.front().t > frames_.front().t) {
    warn("imu0/data.csv: IMU starts after the first frame", std::to_string(imu_.front().t));
  }
  if (imu_.back().t < frames_.back().t) {
    warn("imu0/data.csv: IMU ends before the last frame", std::to_string(imu_.back().t));
  }
}

bool EurocReader::loadFrame(const Frame& f, StereoFrame* out) {
  cv::Mat img[2];
  const std::string* files[2] = {&f.left, &f.right};
  for (int i = 0; i < 2; ++i) {
    try {
      img[i] = readGray8(*files[i]);
    } catch (const std::exception& e) {
      throw std::runtime_error(*files[i] + ": " + e.what());
    }
    if (img[i].empty()) {
      // One undecodable image loses one frame; the estimator sees a longer gap, as after a
      // dropped frame, which it has to handle anyway.
      warn("cam" + std::to_string(i) + ": unreadable images, frame skipped",
           relative(mav0_, *files[i]));
      return false;
    }
    const CameraModel& cam = calib_.stereo.camera(i);
    if (img[i].cols != cam.width() || img[i].rows != cam.height()) {
      throw std::runtime_error(*files[i] + ": image is " + std::to_string(img[i].cols) + "x" +
                               std::to_string(img[i].rows) + " but cam" + std::to_string(i) +
                               "/sensor.yaml gives resolution " + std::to_string(cam.width()) +
                               "x" + std::to_string(cam.height()));
    }
  }
  out->t = f.t;
  out->index = f.index;
  out->left = img[0];
  out->right = img[1];
  return true;
}

bool EurocReader::next(DatasetEvent* event) {
  while (true) {
    const bool frames_left = next_frame_ < frames_.size();
    if (next_imu_ < imu_end_ && (!frames_left || imu_[next_imu_].t <= frames_[next_frame_].t)) {
      event->type = DatasetEvent::Type::kImu;
      event->imu = imu_[next_imu_++];
      return true;
    }
    if (!frames_left) return false;
    const Frame& f = frames_[next_frame_++];
    if (loadFrame(f, &event->frame)) {
      event->type = DatasetEvent::Type::kFrame;
      return true;
    }
  }
}

std::vector<TimeNs> EurocReader::frameTimes() const {
  std::vector<TimeNs> t;
  for (const Frame& f : frames_) t.push_back(f.t);
  return t;
}

void EurocReader::warn(const std::string& kind, const std::string& example) {
  warnings_.add(kind, example);
}

std::vector<std::string> EurocReader::warnings() const { return warnings_.lines(); }

}  // namespace gvio
