#pragma once
// EuRoC/ASL (and TUM-VI, same layout) dataset reader:
//   <seq>/mav0/cam0/data.csv, cam0/data/<file>, cam1/..., imu0/data.csv, */sensor.yaml,
//   optional state_groundtruth_estimate0/data.csv, else mocap0/data.csv (TUM-VI: 120 Hz
//   motion capture, only inside the mocap room for most sequences; the share of frames it
//   covers is reported as a warning). 16-bit images (TUM-VI) are read as v >> 8.
// All CSVs are read and checked when the reader is constructed (they are small); images are
// read from disk only when their frame event is produced. See docs/datasets.md.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gvio/io/dataset.hpp"
#include "gvio/io/warning_tally.hpp"

namespace gvio {

struct EurocReaderOptions {
  // cam0/cam1 rows whose stamps differ by at most this are one stereo pair.
  double stereo_tolerance_s = 1e-3;
  // Frames before (first frame + start_offset_s) are dropped.
  double start_offset_s = 0.0;
  // 0 = all frames after the offset.
  size_t max_frames = 0;
  // IMU samples are yielded from (first yielded frame - imu_lead_s); the last sample at or
  // before that instant is always included, so the first interval can be interpolated.
  double imu_lead_s = 0.0;
  // Used instead of mav0/*/sensor.yaml when set (TUM-VI ships a Kalibr camchain instead).
  std::optional<RigCalibration> calibration;
};

class EurocReader final : public DatasetReader {
 public:
  // `path` is the sequence folder (containing mav0/) or the mav0 folder itself. Throws
  // std::runtime_error naming the file (and line) on input that cannot be read safely.
  explicit EurocReader(const std::string& path, const EurocReaderOptions& options = {});

  bool next(DatasetEvent* event) override;
  const RigCalibration& calibration() const override { return calib_; }
  size_t numFrames() const override { return frames_.size(); }
  std::optional<std::string> groundTruthPath() const override { return gt_path_; }
  std::vector<std::string> warnings() const override;
  std::string name() const override { return name_; }

  const std::string& mav0Dir() const { return mav0_; }
  size_t numImuSamples() const { return imu_.size(); }
  // Stamps of the frames that will be yielded (cam0 times), without reading any image.
  std::vector<TimeNs> frameTimes() const;
  // Share of the frames with a mocap0 pose within 20 ms (1 when the GT is EuRoC's).
  double groundTruthCoverage() const { return mocap_coverage_; }

 private:
  struct CamRow {
    TimeNs t;
    std::string file;  // absolute path of the image
    size_t line;       // line in data.csv, for messages
  };
  struct Frame {
    TimeNs t;
    int index;
    std::string left, right;
  };

  std::vector<CamRow> readCameraCsv(int cam);
  void readImuCsv();
  void pairFrames(const std::vector<CamRow>& c0, const std::vector<CamRow>& c1);
  void selectFrames();
  void reportMocapCoverage();
  bool loadFrame(const Frame& f, StereoFrame* out);
  // Counted warning: one entry per kind, with how often it happened and a first example.
  void warn(const std::string& kind, const std::string& example);

  EurocReaderOptions opt_;
  std::string mav0_;
  std::string name_;
  RigCalibration calib_;
  std::optional<std::string> gt_path_;
  std::vector<ImuSample> imu_;
  std::vector<Frame> frames_;
  size_t next_imu_ = 0;
  size_t next_frame_ = 0;
  size_t imu_end_ = 0;  // one past the last IMU sample yielded
  double mocap_coverage_ = 1.0;
  WarningTally warnings_;
};

}  // namespace gvio
