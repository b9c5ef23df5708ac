#pragma once
// The live input of `gvio ros`: camera and IMU messages pushed by the ROS callbacks (any
// thread) become the time-ordered events the pipeline reads from every dataset reader
// (gvio/io/dataset.hpp), so a live rig runs through the same Runner as `gvio run`. No ROS
// header here: the node converts messages (gvio/io/ros_messages.hpp) and pushes samples.
//
// Live behaviour (docs/ros.md):
//  - Left and right images pair by stamp (within stereo_tolerance_s); an image whose partner
//    never comes is dropped once a newer pair forms or unpaired_timeout_s of stamps passed.
//  - IMU ahead of the images waits: a sample is delivered only once a frame at or after its
//    stamp is pending. A frame waits for the IMU to reach its stamp, at most imu_wait_s of
//    wall time, then goes on without (counted).
//  - When the pipeline falls behind, at most max_pending_frames frames wait; a newer frame
//    drops the oldest waiting one (counted), never an unbounded queue.
//  - Bad input is dropped, counted and reported in words (the return value of push*):
//    images of the wrong size or type, NaN/implausible IMU, zero stamps, stamps that do not
//    increase. A stream whose stamps jump back by more than jump_back_s (a looped bag, a
//    restarted driver) resets the source; the pipeline then restarts the estimator.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "gvio/io/dataset.hpp"
#include "gvio/io/warning_tally.hpp"

namespace gvio {

struct LiveSourceOptions {
  double stereo_tolerance_s = 0.001;
  double unpaired_timeout_s = 0.5;
  double imu_wait_s = 0.1;
  size_t max_pending_frames = 2;
  size_t max_pending_imu = 4000;  // IMU waiting for a frame; beyond, the oldest is dropped
  double jump_back_s = 1.0;
  std::string name = "live";
};

struct LiveSourceStats {
  size_t imu_received = 0, imu_delivered = 0, imu_rejected = 0;
  size_t images_received[2] = {0, 0}, images_rejected[2] = {0, 0};
  size_t images_unpaired = 0;
  size_t frames_paired = 0;       // stereo pairs formed
  size_t frames_delivered = 0;    // handed to the pipeline
  size_t frames_dropped = 0;      // pairs dropped because the pipeline was behind (or a reset)
  size_t frames_without_imu = 0;  // delivered before the IMU reached their stamp
  size_t time_resets = 0;
};

class LiveSource final : public DatasetReader {
 public:
  using Clock = std::chrono::steady_clock;
  LiveSource(const RigCalibration& rig, const LiveSourceOptions& options);

  // Producers (any thread). "" when accepted, else what was wrong (the sample is dropped).
  std::string pushImu(const ImuSample& s);
  // `gray` CV_8UC1 of the camera's calibrated size; the source keeps it (no copy).
  std::string pushImage(int cam, TimeNs t, const cv::Mat& gray);
  // A message the caller could not convert (bad encoding, malformed): counted and reported.
  void rejectImage(int cam, const std::string& why);
  // No more input: next() delivers what is pending, then returns false.
  void close();

  // Consumer (the pipeline's thread): blocks until an event is ready or the source closed.
  bool next(DatasetEvent* event) override;
  bool live() const override { return true; }
  const RigCalibration& calibration() const override { return rig_; }
  size_t numFrames() const override { return 0; }
  std::optional<std::string> groundTruthPath() const override { return std::nullopt; }
  std::vector<std::string> warnings() const override;
  std::string name() const override { return opt_.name; }

  LiveSourceStats stats() const;
  // When the pair of frame `t` was complete (wall clock), for latency; forgets it.
  std::optional<Clock::time_point> takeArrival(TimeNs t);

 private:
  struct Image {
    TimeNs t;
    cv::Mat gray;
  };
  struct Frame {
    StereoFrame frame;
    Clock::time_point arrival;
  };
  enum Stream { kImu = 0, kCam0 = 1, kCam1 = 2 };
  // Checks the stamp of stream `s` against its last one: false to drop the message (*why
  // set); a jump back resets the source first.
  bool admitStamp(Stream s, TimeNs t, std::string* why);
  void resetLocked(Stream by, TimeNs t_new);
  void pairLocked(int cam, TimeNs t, const cv::Mat& gray);
  std::string reject(const std::string& kind, const std::string& example);

  RigCalibration rig_;
  LiveSourceOptions opt_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<ImuSample> imu_;
  std::deque<Image> unpaired_[2];
  std::deque<Frame> frames_;
  std::map<TimeNs, Clock::time_point> arrivals_;
  TimeNs last_in_[3] = {-1, -1, -1};
  // After a reset caused by one stream, the others' old-epoch messages (stamps beyond the
  // new epoch's start + jump_back_s) are dropped until their own stamps jump back too.
  bool stale_[3] = {false, false, false};
  TimeNs epoch_start_ = -1;
  TimeNs last_frame_t_ = -1;
  int next_index_ = 0;
  bool closed_ = false;
  LiveSourceStats stats_;
  WarningTally tally_;
};

}  // namespace gvio
