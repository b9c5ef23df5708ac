#include "gvio/pipeline/runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "gvio/backend/estimator.hpp"
#include "gvio/pipeline/bounded_queue.hpp"
#include "gvio/pipeline/prefetch_reader.hpp"
#include "gvio/pipeline/progress.hpp"

namespace gvio {
namespace {

// One unit of work for the back-end: the IMU samples since the previous frame, then a frame.
struct BackendItem {
  std::vector<ImuSample> imu;
  FrameObservations obs;
  bool has_frame = false;
  FrontendStats frontend;  // the front-end's counts for this frame
  StereoFrame images;      // only when mapping (cv::Mat shares the pixels, no copy)
};

// Integrates the gyro between two frame times with the current bias estimate: the rotation
// prior R_ck_ckm1 for the front-end (left-camera points from frame k-1 into frame k).
std::optional<Mat3> gyroPrior(const std::vector<ImuSample>& imu, TimeNs t0, TimeNs t1,
                              const Vec3& b_g, const SE3& T_b_c0) {
  if (imu.empty() || t1 <= t0) return std::nullopt;
  Mat3 R_b0_b1 = Mat3::Identity();
  TimeNs t = t0;
  for (size_t i = 0; i < imu.size() && t < t1; ++i) {
    const TimeNs t_next = (i + 1 < imu.size()) ? std::min(imu[i + 1].t, t1) : t1;
    if (t_next <= t) continue;
    R_b0_b1 = R_b0_b1 * so3::exp((imu[i].gyro - b_g) * nsToSec(t_next - t));
    t = t_next;
  }
  const Mat3 R_b_c = T_b_c0.rotation();
  // p_c1 = R_c_b R_b1_b0 R_b_c p_c0
  return Mat3(R_b_c.transpose() * R_b0_b1.transpose() * R_b_c);
}

// Keeps new segments continuous with the previous one: after a restart, the new estimator's
// world frame is mapped onto the old one by the yaw and translation that put the first new
// pose onto the last good pose (both frames are gravity aligned, so roll/pitch agree).
class SegmentStitcher {
 public:
  void startSegment() { need_anchor_ = have_last_; }
  SE3 apply(const SE3& T_w_b) {
    if (need_anchor_) {
      const Mat3 R = last_.rotation() * T_w_b.rotation().transpose();
      const double yaw = std::atan2(R(1, 0), R(0, 0));
      const Mat3 R_yaw = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
      fix_ = SE3(R_yaw, last_.translation() - R_yaw * T_w_b.translation());
      need_anchor_ = false;
    }
    const SE3 out = fix_ * T_w_b;
    last_ = out;
    have_last_ = true;
    return out;
  }
  // The current segment's correction (estimator world -> stitched world).
  const SE3& transform() const { return fix_; }

 private:
  SE3 fix_, last_;
  bool have_last_ = false, need_anchor_ = false;
};

class BackendWorker {
 public:
  BackendWorker(const SystemConfig& cfg, const RigCalibration& rig, RunResult* result,
                FrameCallback callback = {}, FrameCallbackOptions callback_options = {})
      : cfg_(cfg),
        est_(rig, cfg.backend),
        result_(result),
        callback_(std::move(callback)),
        callback_options_(callback_options) {
    stitcher_.startSegment();
    result_->segments = 1;
  }

  void process(const BackendItem& item) {
    for (const ImuSample& s : item.imu) {
      if (last_imu_t_ >= 0 && s.t < last_imu_t_) timeWentBack("IMU", nsToSec(last_imu_t_ - s.t));
      if (last_imu_t_ >= 0 && nsToSec(s.t - last_imu_t_) > cfg_.pipeline.max_time_gap_s)
        restart("IMU gap of " + std::to_string(nsToSec(s.t - last_imu_t_)) + " s");
      last_imu_t_ = s.t;
      est_.addImu(s);
    }
    if (!item.has_frame) return;
    const FrameObservations& obs = item.obs;
    if (first_frame_t_ < 0) first_frame_t_ = obs.t;
    if (last_frame_t_ >= 0 && obs.t <= last_frame_t_)
      timeWentBack("frame", nsToSec(last_frame_t_ - obs.t));
    if (last_frame_t_ >= 0 && nsToSec(obs.t - last_frame_t_) > cfg_.pipeline.max_time_gap_s)
      restart("frame gap of " + std::to_string(nsToSec(obs.t - last_frame_t_)) + " s");
    last_frame_t_ = obs.t;

    int stereo = 0;
    for (const auto& f : obs.features) stereo += f.has_right ? 1 : 0;
    poor_frames_ = stereo < cfg_.pipeline.lost_min_features ? poor_frames_ + 1 : 0;

    FrameRecord rec;
    rec.t = obs.t;
    rec.frontend = item.frontend;
    const auto t0 = std::chrono::steady_clock::now();
    const State s = est_.addFrame(obs);
    rec.backend_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const EstimatorStatus st = est_.status();
    const bool finite = s.T_w_b.translation().allFinite() && s.v_w.allFinite();
    if (s.valid && finite && st == EstimatorStatus::kTracking) {
      if (result_->init_method.empty()) {
        result_->init_method = est_.stats().init_method;
        result_->init_time_s = nsToSec(obs.t - first_frame_t_);
        rec.first_pose = true;
      }
      rec.has_pose = true;
      result_->trajectory.push_back({obs.t, stitcher_.apply(s.T_w_b)});
      if (cfg_.pipeline.pose_covariance || (callback_ && callback_options_.covariance))
        poseCovariance(s);
      if (++posed_frames_ % kLandmarkEvery == 0) recordLandmarks();
      result_->time_offset_s = est_.timeOffset();
      result_->right_trigger_offset_s = est_.rightTriggerOffset();
      auto& hist = result_->time_offset_history;
      const double t_s = nsToSec(obs.t - first_frame_t_);
      if (hist.empty() || t_s >= hist.back().first + 1.0) hist.push_back({t_s, est_.timeOffset()});
      maybeMap(item, result_->trajectory.back().T_w_b);
      b_g_ = s.b_g;
    } else {
      ++result_->frames_lost;
    }
    const int failures_before = result_->failures;
    if (st == EstimatorStatus::kLost || st == EstimatorStatus::kDiverged || (s.valid && !finite)) {
      restart(std::string("estimator ") + (finite ? toString(st) : "produced NaN"),
              st == EstimatorStatus::kLost && finite);
    } else if (est_.initialized() && poor_frames_ >= cfg_.pipeline.lost_frames) {
      restart("fewer than " + std::to_string(cfg_.pipeline.lost_min_features) +
                  " stereo features for " + std::to_string(poor_frames_) + " frames",
              true);
    }
    rec.restart = result_->failures != failures_before;
    result_->frame_log.push_back(rec);
    if (callback_) notify(rec, s, st);
    std::lock_guard<std::mutex> lock(bias_mutex_);
    bias_after_.push_back(b_g_);
    bias_cv_.notify_all();
  }

  // Dense stereo + triangulation + fusion of frames spaced by the pipeline's map keyframe
  // policy, at the back-end's (stitched) pose estimate.
  void maybeMap(const BackendItem& item, const SE3& T_w_b) {
    if (!result_->mapper || item.images.left.empty()) return;
    if (mapped_any_) {
      const SE3 d = last_mapped_.inverse() * T_w_b;
      const double angle_deg = so3::log(d.so3()).norm() * 180.0 / M_PI;
      if (d.translation().norm() < cfg_.pipeline.map_keyframe_dist_m &&
          angle_deg < cfg_.pipeline.map_keyframe_angle_deg)
        return;
    }
    result_->mapper->addKeyframe(item.images, T_w_b);
    last_mapped_ = T_w_b;
    mapped_any_ = true;
    ++result_->mapped_frames;
  }

  // The gyro bias as estimated once frame `frame` (0-based, counted by the back-end) was
  // processed; zero before the first frame. Waits for the back-end thread to get there, so
  // what the front-end sees does not depend on thread timing (deterministic threaded runs).
  // After fail() it returns the latest estimate instead of waiting.
  Vec3 gyroBiasAfter(long frame) const {
    if (frame < 0) return Vec3::Zero();
    std::unique_lock<std::mutex> lock(bias_mutex_);
    bias_cv_.wait(lock, [&] { return long(bias_after_.size()) > frame || failed_; });
    if (long(bias_after_.size()) > frame) return bias_after_[frame];
    return bias_after_.empty() ? Vec3::Zero() : bias_after_.back();
  }
  void fail(const std::string& what) {
    std::lock_guard<std::mutex> lock(bias_mutex_);
    if (error_.empty()) error_ = what;
    failed_ = true;
    bias_cv_.notify_all();
  }
  std::string error() const {
    std::lock_guard<std::mutex> lock(bias_mutex_);
    return error_;
  }
  void finish() {
    result_->timers.merge(est_.timers(), "backend.");
    addStats();
    recordLandmarks();
  }

 private:
  // The frame's outcome for the frame callback (gvio ros), in the stitched frame.
  void notify(const FrameRecord& rec, const State& s, EstimatorStatus st) {
    FrameUpdate u;
    u.t = rec.t;
    u.has_pose = rec.has_pose;
    u.status = st == EstimatorStatus::kUninitialized ? "initializing" : toString(st);
    u.restart = rec.restart;
    u.failures = result_->failures;
    u.segments = result_->segments;
    u.frames_processed = result_->frame_log.size();
    u.frames_with_pose = result_->trajectory.size();
    u.frontend = rec.frontend;
    u.backend_ms = rec.backend_ms;
    if (rec.has_pose) {
      // The correction that placed this pose (a restart after it changes it only at the
      // next segment's first pose).
      const SE3& fix = stitcher_.transform();
      u.T_w_b = result_->trajectory.back().T_w_b;
      u.v_w = fix.rotation() * s.v_w;
      u.b_g = s.b_g;
      u.b_a = s.b_a;
      if (callback_options_.covariance && last_cov_.allFinite()) {
        u.covariance = last_cov_;
        u.has_covariance = true;
      }
    }
    if (callback_options_.landmarks && est_.initialized()) {
      const SE3& fix = stitcher_.transform();
      for (const auto& [id, p_w] : est_.landmarkPositions(kLandmarkMinFrames))
        if (p_w.allFinite()) u.landmarks.push_back(fix * p_w);
    }
    callback_(u);
  }

  // The latest pose's covariance in the stitched world frame (last_cov_, NaN when the
  // back-end has none), appended to trajectory_cov with pipeline.pose_covariance.
  void poseCovariance(const State& s) {
    Mat6 C;
    last_cov_.setConstant(std::numeric_limits<double>::quiet_NaN());
    if (est_.latestPoseCovariance(&C)) {
      // (dt_w, dphi_b) in the estimator's world -> (dt, dtheta) both in the stitched world.
      const Mat3 R_fix = stitcher_.transform().rotation();
      Mat6 J = Mat6::Zero();
      J.topLeftCorner<3, 3>() = R_fix;
      J.bottomRightCorner<3, 3>() = R_fix * s.T_w_b.rotation();
      last_cov_ = J * C * J.transpose();
    }
    if (cfg_.pipeline.pose_covariance) result_->trajectory_cov.push_back(last_cov_);
  }

  // Stamps that go back (a replayed recording looping, a restarted driver): the estimator
  // cannot integrate backwards; it starts from scratch in a new stitched segment.
  void timeWentBack(const char* stream, double by_s) {
    const std::string why =
        std::string(stream) + " time went back by " + std::to_string(by_s) + " s";
    if (est_.initialized()) {
      restart(why);
    } else {
      spdlog::warn("{}: the estimator starts again", why);
      est_.reset();
    }
    last_imu_t_ = last_frame_t_ = -1;
  }

  // A tracking loss (`lost`) may continue from the last state in the same world frame
  // (pipeline.restart_continue); anything else starts from scratch in a stitched segment.
  void restart(const std::string& why, bool lost = false) {
    if (!est_.initialized()) return;  // nothing to lose yet
    recordLandmarks();
    ++result_->failures;
    result_->timers.merge(est_.timers(), "backend.");
    addStats();
    if (lost && cfg_.pipeline.restart_continue && est_.restartFromLatest()) {
      spdlog::warn("tracking lost ({}), restarting the estimator from its last state", why);
      result_->failure_reasons.push_back(why + " (continued from the last state)");
      ++result_->continued_restarts;
    } else {
      spdlog::warn("tracking lost ({}), restarting the estimator", why);
      result_->failure_reasons.push_back(why);
      est_.reset();
      stitcher_.startSegment();
      ++result_->segments;
    }
    poor_frames_ = 0;
  }

  // The window's landmarks into the run's sparse map (the latest estimate of each), in the
  // stitched frame: those seen by kLandmarkMinFrames frames. Every kLandmarkEvery posed
  // frames, before a restart and at the end.
  void recordLandmarks() {
    if (!est_.initialized()) return;
    const SE3& fix = stitcher_.transform();
    for (const auto& [id, p_w] : est_.landmarkPositions(kLandmarkMinFrames))
      if (p_w.allFinite()) result_->landmarks[id] = fix * p_w;
  }

  // The estimator's counts restart with each segment: sum them up.
  void addStats() {
    const BackendStats& st = est_.stats();
    HealthInputs& h = result_->backend_health;
    h.static_frames += st.static_frames;
    h.static_speed_violations += st.static_speed_violations;
    h.max_static_speed = std::max(h.max_static_speed, st.max_static_speed);
    h.outliers_dropped += st.outliers_dropped;
  }

  const SystemConfig& cfg_;
  Estimator est_;
  RunResult* result_;
  FrameCallback callback_;
  FrameCallbackOptions callback_options_;
  Mat6 last_cov_ = Mat6::Constant(std::numeric_limits<double>::quiet_NaN());
  SegmentStitcher stitcher_;
  TimeNs last_imu_t_ = -1, last_frame_t_ = -1, first_frame_t_ = -1;
  int poor_frames_ = 0;
  static constexpr long kLandmarkEvery = 4;
  static constexpr int kLandmarkMinFrames = 6;  // seen from 3 poses: depth from parallax
  long posed_frames_ = 0;
  SE3 last_mapped_;
  bool mapped_any_ = false;
  Vec3 b_g_ = Vec3::Zero();  // back-end thread only
  mutable std::mutex bias_mutex_;
  mutable std::condition_variable bias_cv_;
  std::vector<Vec3> bias_after_;  // b_g_ after each processed frame
  bool failed_ = false;
  std::string error_;
};

// Where the IMU and the processed frames lie in time: for the health verdict (IMU that never
// overlaps the images, or starts after them).
void noteSpan(TimeNs t, TimeNs* first, TimeNs* last) {
  if (*first < 0 || t < *first) *first = t;
  if (t > *last) *last = t;
}

}  // namespace

Runner::Runner(const SystemConfig& cfg, const RigCalibration& rig) : cfg_(cfg), rig_(rig) {}

Frontend Runner::makeFrontend() const {
  std::unique_ptr<StereoMatcher> matcher;
  if (cfg_.frontend.stereo.matcher == "searaft")
    matcher = makeStereoMatcher("searaft", cfg_.frontend, rig_.stereo, learned_stereo_);
  std::unique_ptr<DenseFlow> temporal_flow;
  if (cfg_.frontend.temporal.tracker == "searaft" && learned_temporal_)
    temporal_flow = learned_temporal_(cfg_.frontend);
  return Frontend(cfg_.frontend, rig_.stereo, std::move(matcher), std::move(temporal_flow));
}

namespace {

// The frames the run will process (after start_frame / max_frames); throws, before any
// work, for settings the run cannot honour.
size_t framesToRun(const PipelineConfig& pc, const DatasetReader& reader) {
  if (pc.prefetch_frames < 0) throw std::invalid_argument("pipeline.prefetch_frames must be >= 0");
  if (pc.start_frame > 0 && size_t(pc.start_frame) >= reader.numFrames())
    throw std::invalid_argument("pipeline.start_frame=" + std::to_string(pc.start_frame) +
                                " is past the end: " + reader.name() + " has " +
                                std::to_string(reader.numFrames()) + " stereo frames");
  if (pc.gyro_bias_lag_frames < 1)
    throw std::invalid_argument("pipeline.gyro_bias_lag_frames must be >= 1");
  if (reader.live()) {  // until the source closes (or max_frames)
    if (pc.start_frame > 0)
      throw std::invalid_argument("pipeline.start_frame does not apply to a live source");
    return pc.max_frames > 0 ? size_t(pc.max_frames) : std::numeric_limits<size_t>::max();
  }
  const size_t available =
      reader.numFrames() > size_t(pc.start_frame) ? reader.numFrames() - pc.start_frame : 0;
  return pc.max_frames > 0 ? std::min<size_t>(available, pc.max_frames) : available;
}

// Counts, health and timings once the frames are done (or the run stopped).
void finishResult(RunResult& result, const PipelineConfig& pc, const Frontend& frontend,
                  const TimerRegistry& pipeline_timers, const DatasetReader& reader,
                  std::chrono::steady_clock::time_point t_start) {
  result.frames_with_pose = result.trajectory.size();
  if (reader.live()) result.frames_total = result.frames_processed;  // what the source gave
  result.frontend = frontend.totalStats();
  result.timers.merge(frontend.timers());  // already named "frontend.*"
  result.timers.merge(pipeline_timers, "pipeline.");
  if (result.mapper) result.timers.merge(result.mapper->timers());
  result.dataset_warnings = reader.warnings();
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  result.peak_memory_mib = peakMemoryMiB();
  const double ratio =
      result.frames_total ? double(result.frames_with_pose) / result.frames_total : 0.0;
  result.success = !result.interrupted && ratio >= pc.success_min_ratio;
  HealthInputs& h = result.backend_health;
  h.failures = result.failures;
  h.continued_restarts = result.continued_restarts;
  h.failure_reasons = result.failure_reasons;
  h.frames_processed = result.frames_processed;
  h.frames_with_pose = result.frames_with_pose;
  result.health = assessHealth(result.trajectory, h, pc.health);
}

// The photometric refinement runs once, at the end, on the kept keyframe images with their
// estimated poses (docs/mapping.md): during the run the map is still growing, and the fused
// voxel entries, not the refined primitives, are what later keyframes update.
void refineMap(RunResult& result, const MappingConfig& mc) {
  if (!result.mapper || mc.photometric_iters <= 0) return;
  if (result.interrupted) {
    spdlog::warn("interrupted: photometric map refinement skipped");
    return;
  }
  const MapRefinement& mr = result.mapper->refine();
  if (mr.done)
    spdlog::info("map refinement: {} steps on {} keyframes, keyframe PSNR {:.2f} -> {:.2f} dB",
                 mr.stats.iterations, mr.keyframes_kept, mr.psnr_before_db, mr.psnr_after_db);
}

// The front-end thread's work per dataset event: IMU samples are collected for the next
// back-end item and the gyro prior; a frame is paced (realtime), tracked with the prior from
// the lagged bias, and handed to the back-end through `deliver`.
struct FrameFeeder {
  const PipelineConfig& pc;
  const StereoCalibration& stereo;
  Frontend& frontend;
  BackendWorker& backend;
  RunResult& result;
  std::function<void(BackendItem&&)> deliver;
  ProgressBar& progress;
  TimerRegistry timers{};
  BackendItem pending{};
  std::vector<ImuSample> since_last_frame{};  // for the gyro prior
  TimeNs prev_frame_t = -1, first_frame_t = -1;
  size_t seen_frames = 0;
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();

  void onEvent(const DatasetEvent& ev) {
    HealthInputs& span = result.backend_health;
    if (ev.type == DatasetEvent::Type::kImu) {
      ++span.imu_samples;
      noteSpan(ev.imu.t, &span.imu_first_t, &span.imu_last_t);
      pending.imu.push_back(ev.imu);
      since_last_frame.push_back(ev.imu);
      return;
    }
    if (seen_frames++ < size_t(pc.start_frame)) {
      // Skipped frames still deliver their IMU so the estimator sees a continuous stream.
      since_last_frame.clear();
      return;
    }
    if (pc.realtime) {
      if (first_frame_t < 0) first_frame_t = ev.frame.t;
      std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(ev.frame.t - first_frame_t));
    }
    noteSpan(ev.frame.t, &span.frame_first_t, &span.frame_last_t);
    ScopedTimer frame_timer(&timers, "frame");
    std::optional<Mat3> prior;
    if (pc.gyro_prior && prev_frame_t >= 0) {
      // The bias the back-end had gyro_bias_lag_frames frames ago, in both modes: the
      // threaded run then matches the sequential one exactly (docs/pipeline.md).
      const long k = static_cast<long>(result.frames_processed);
      prior = gyroPrior(since_last_frame, prev_frame_t, ev.frame.t,
                        backend.gyroBiasAfter(k - pc.gyro_bias_lag_frames), stereo.T_b_c(0));
    }
    pending.obs = frontend.process(ev.frame, prior);
    pending.frontend = frontend.lastStats();
    pending.has_frame = true;
    if (result.mapper) pending.images = ev.frame;
    prev_frame_t = ev.frame.t;
    since_last_frame.clear();
    deliver(std::move(pending));
    pending = BackendItem{};
    ++result.frames_processed;
    progress.update(result.frames_processed);
  }
};

}  // namespace

namespace {

// Reads events into the feeder until the frames are done, the stop flag or a back-end error.
// An exception out of the reader (a corrupt image), the front-end or the back-end ends the
// run: what was done is kept, marked partial, with the error (RunResult::error).
void feedEvents(DatasetReader& source, FrameFeeder& feeder, BackendWorker& backend,
                RunResult& result, const std::atomic<bool>* stop) {
  DatasetEvent ev;
  try {
    while (result.frames_processed < result.frames_total && source.next(&ev)) {
      if (stop && stop->load()) {
        result.interrupted = true;
        break;
      }
      feeder.onEvent(ev);
      if (!backend.error().empty()) break;
    }
  } catch (const std::exception& e) {
    result.error = e.what();
    backend.fail(e.what());  // a front-end waiting for a bias must not wait for ever
  }
}

}  // namespace

RunResult Runner::run(DatasetReader& reader, const std::atomic<bool>* stop) {
  RunResult result;
  const auto t_start = std::chrono::steady_clock::now();
  const PipelineConfig& pc = cfg_.pipeline;
  result.frames_total = framesToRun(pc, reader);
  result.time_offset_estimated = cfg_.backend.time_offset_estimate;
  result.time_offset_s = cfg_.backend.time_offset_initial_s;

  Frontend frontend = makeFrontend();
  if (cfg_.mapping.enabled)
    result.mapper =
        std::make_shared<GaussianMapper>(cfg_.mapping, cfg_.frontend, rig_.stereo, learned_stereo_);
  BackendWorker backend(cfg_, rig_, &result, frame_callback_, frame_callback_options_);
  BoundedQueue<BackendItem> queue(pc.queue_capacity);
  std::thread backend_thread;
  if (pc.threaded) {
    // A back-end exception ends the run like a front-end one (the queue closes: push returns).
    backend_thread = std::thread([&] {
      try {
        while (auto item = queue.pop()) backend.process(*item);
      } catch (const std::exception& e) {
        backend.fail(e.what());
        queue.close();
      }
    });
  }
  // Leaving early must not leave the back-end thread joinable (std::terminate): join it.
  struct JoinOnExit {
    BoundedQueue<BackendItem>& q;
    std::thread& t;
    ~JoinOnExit() {
      q.close();
      if (t.joinable()) t.join();
    }
  } join_on_exit{queue, backend_thread};
  auto deliver = [&](BackendItem&& item) {
    if (pc.threaded) {
      queue.push(std::move(item));
    } else {
      backend.process(item);
    }
  };

  ProgressBar progress(result.frames_total, pc.progress && !reader.live());
  FrameFeeder feeder{pc, rig_.stereo, frontend, backend, result, deliver, progress};
  // Image decoding on its own thread, ahead of the front-end (gone before reader.warnings()).
  std::unique_ptr<PrefetchReader> prefetch;
  if (pc.prefetch_frames > 0 && !reader.live())  // a live source's images are decoded
    prefetch = std::make_unique<PrefetchReader>(reader, static_cast<size_t>(pc.prefetch_frames));
  DatasetReader& source = prefetch ? static_cast<DatasetReader&>(*prefetch) : reader;
  feedEvents(source, feeder, backend, result, stop);
  prefetch.reset();
  if (pc.threaded) {
    queue.close();
    backend_thread.join();
  }
  if (result.error.empty()) result.error = backend.error();
  if (!result.error.empty()) {
    result.interrupted = true;
    spdlog::error("run stopped after {} frames: {}", result.frames_processed, result.error);
  }
  backend.finish();
  refineMap(result, cfg_.mapping);
  finishResult(result, pc, frontend, feeder.timers, reader, t_start);
  progress.finish();
  return result;
}

}  // namespace gvio
