#include "gvio/ros/live_source.hpp"

#include <cmath>

namespace gvio {

namespace {
const char* const kStreamName[3] = {"IMU", "cam0", "cam1"};

std::string ms(double s) { return std::to_string(static_cast<long>(std::lround(s * 1e3))) + " ms"; }
}  // namespace

LiveSource::LiveSource(const RigCalibration& rig, const LiveSourceOptions& options)
    : rig_(rig), opt_(options) {}

std::string LiveSource::reject(const std::string& kind, const std::string& example) {
  tally_.add(kind, example);
  return kind + (example.empty() ? "" : " (" + example + ")");
}

bool LiveSource::admitStamp(Stream s, TimeNs t, std::string* why) {
  const char* name = kStreamName[s];
  if (t <= 0) {
    *why = reject(std::string(name) + ": messages without a header stamp dropped", "");
    return false;
  }
  if (stale_[s]) {
    if (t > epoch_start_ + secToNs(opt_.jump_back_s)) {
      *why = reject(std::string(name) + ": messages from before a time reset dropped",
                    "stamp " + std::to_string(nsToSec(t)) + " s");
      return false;
    }
    stale_[s] = false;
  }
  const TimeNs last = last_in_[s];
  if (last >= 0 && t <= last) {
    if (nsToSec(last - t) > opt_.jump_back_s) {
      resetLocked(s, t);
    } else {
      *why = reject(std::string(name) + ": stamps that do not increase dropped",
                    "back by " + ms(nsToSec(last - t)));
      return false;
    }
  }
  last_in_[s] = t;
  return true;
}

void LiveSource::resetLocked(Stream by, TimeNs t_new) {
  ++stats_.time_resets;
  tally_.add("time resets (a stream's stamps jumped back)",
             std::string(kStreamName[by]) + " back by " +
                 std::to_string(nsToSec(last_in_[by] - t_new)) + " s");
  // The IMU waiting for a frame and frames not yet delivered belong to the old epoch: the
  // pipeline sees the stamps go back at the next event and restarts its estimator.
  stats_.frames_dropped += frames_.size();
  frames_.clear();
  arrivals_.clear();
  imu_.clear();
  for (auto& u : unpaired_) u.clear();
  last_frame_t_ = -1;
  epoch_start_ = t_new;
  for (int s = 0; s < 3; ++s) {
    last_in_[s] = -1;
    stale_[s] = s != by;
  }
}

std::string LiveSource::pushImu(const ImuSample& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.imu_received;
  std::string why;
  const std::string bad = imuSampleProblem(s);
  if (!bad.empty()) {
    why =
        reject("IMU: samples " + bad + " dropped", "stamp " + std::to_string(nsToSec(s.t)) + " s");
  } else if (admitStamp(kImu, s.t, &why)) {
    imu_.push_back(s);
    if (imu_.size() > opt_.max_pending_imu) {
      imu_.pop_front();
      tally_.add("IMU: samples dropped while no image came (buffer full)", "");
    }
    cv_.notify_all();
    return "";
  }
  ++stats_.imu_rejected;
  return why;
}

void LiveSource::rejectImage(int cam, const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.images_received[cam];
  ++stats_.images_rejected[cam];
  tally_.add(std::string(kStreamName[1 + cam]) + ": images dropped", why);
}

std::string LiveSource::pushImage(int cam, TimeNs t, const cv::Mat& gray) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.images_received[cam];
  const auto& model = *rig_.stereo.cameraPtr(cam);
  std::string why;
  if (gray.type() != CV_8UC1 || gray.cols != model.width() || gray.rows != model.height()) {
    why = reject(std::string(kStreamName[1 + cam]) + ": images of the wrong size dropped",
                 std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + ", calibration " +
                     std::to_string(model.width()) + "x" + std::to_string(model.height()));
  } else if (admitStamp(cam == 0 ? kCam0 : kCam1, t, &why)) {
    pairLocked(cam, t, gray);
    return "";
  }
  ++stats_.images_rejected[cam];
  return why;
}

void LiveSource::pairLocked(int cam, TimeNs t, const cv::Mat& gray) {
  std::deque<Image>& other = unpaired_[1 - cam];
  const TimeNs tol = secToNs(opt_.stereo_tolerance_s);
  // Partners older than the match never pair now (both streams' stamps increase).
  while (!other.empty() && other.front().t < t - tol) {
    other.pop_front();
    ++stats_.images_unpaired;
  }
  if (other.empty() || other.front().t > t + tol) {
    std::deque<Image>& mine = unpaired_[cam];
    mine.push_back({t, gray});
    while (!mine.empty() && mine.front().t < t - secToNs(opt_.unpaired_timeout_s)) {
      mine.pop_front();
      ++stats_.images_unpaired;
    }
    return;
  }
  Frame f;
  f.frame.left = cam == 0 ? gray : other.front().gray;
  f.frame.right = cam == 0 ? other.front().gray : gray;
  f.frame.t = cam == 0 ? t : other.front().t;  // the left image's stamp
  other.pop_front();
  f.arrival = Clock::now();
  ++stats_.frames_paired;
  if (f.frame.t <= last_frame_t_) {  // within the tolerance of the previous pair
    ++stats_.frames_dropped;
    tally_.add("stereo pairs out of order dropped", "");
    return;
  }
  last_frame_t_ = f.frame.t;
  arrivals_[f.frame.t] = f.arrival;
  frames_.push_back(std::move(f));
  while (frames_.size() > opt_.max_pending_frames) {
    arrivals_.erase(frames_.front().frame.t);
    frames_.pop_front();
    ++stats_.frames_dropped;
  }
  while (arrivals_.size() > 256) arrivals_.erase(arrivals_.begin());
  cv_.notify_all();
}

void LiveSource::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_ = true;
  cv_.notify_all();
}

bool LiveSource::next(DatasetEvent* ev) {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (!frames_.empty()) {
      Frame& f = frames_.front();
      if (!imu_.empty() && imu_.front().t <= f.frame.t) {
        ev->type = DatasetEvent::Type::kImu;
        ev->imu = imu_.front();
        imu_.pop_front();
        ++stats_.imu_delivered;
        return true;
      }
      const bool covered = last_in_[kImu] >= f.frame.t;
      const auto deadline = f.arrival + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(opt_.imu_wait_s));
      if (covered || closed_ || Clock::now() >= deadline) {
        if (!covered) {
          ++stats_.frames_without_imu;
          tally_.add("frames delivered before the IMU reached their stamp",
                     "waited " + ms(opt_.imu_wait_s));
        }
        ev->type = DatasetEvent::Type::kFrame;
        ev->frame = std::move(f.frame);
        ev->frame.index = next_index_++;
        frames_.pop_front();
        ++stats_.frames_delivered;
        return true;
      }
      cv_.wait_until(lock, deadline);
      continue;
    }
    if (closed_) return false;
    cv_.wait(lock);
  }
}

std::vector<std::string> LiveSource::warnings() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> w = tally_.lines();
  if (stats_.frames_dropped > 0)
    w.push_back("stereo pairs dropped because the pipeline was behind: " +
                std::to_string(stats_.frames_dropped) + " of " +
                std::to_string(stats_.frames_paired));
  if (stats_.images_unpaired > 0)
    w.push_back("images without a partner within " + ms(opt_.stereo_tolerance_s) + ": " +
                std::to_string(stats_.images_unpaired));
  return w;
}

LiveSourceStats LiveSource::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::optional<LiveSource::Clock::time_point> LiveSource::takeArrival(TimeNs t) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = arrivals_.find(t);
  if (it == arrivals_.end()) return std::nullopt;
  const auto a = it->second;
  arrivals_.erase(arrivals_.begin(), std::next(it));
  return a;
}

}  // namespace gvio
