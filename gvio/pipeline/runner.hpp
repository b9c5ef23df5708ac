#pragma once
// The system end to end: a dataset reader feeds the front-end (thread 1), whose
// FrameObservations and the IMU samples reach the back-end (thread 2) through a bounded queue
// (the paper's parallel front-end/back-end). Tracking loss restarts the estimator in a new
// segment. Deterministic in both modes: the only value the back-end hands back to the
// front-end (the gyro bias for the rotation prior) is taken a fixed number of frames back
// (pipeline.gyro_bias_lag_frames), waiting for it if need be, so the threaded run equals the
// sequential one bit for bit (docs/pipeline.md, "Determinism").
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/core/timer.hpp"
#include "gvio/frontend/frontend.hpp"
#include "gvio/io/dataset.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/mapping/gaussian_mapper.hpp"
#include "gvio/pipeline/health.hpp"
#include "gvio/pipeline/system_config.hpp"

namespace gvio {

// What happened in one processed frame: frames.csv and the report's per-frame plots.
struct FrameRecord {
  TimeNs t = 0;
  bool has_pose = false;    // the frame got a tracking pose
  bool first_pose = false;  // the run's first pose (initialization done)
  bool restart = false;     // the estimator restarted after this frame
  FrontendStats frontend;   // this frame's counts and stage times
  double backend_ms = 0.0;  // Estimator::addFrame
};

// What the back-end produced for one frame, handed to Runner's frame callback on the
// back-end thread right after the frame (gvio ros publishes it). Poses are in the run's
// stitched world frame (as in RunResult::trajectory), gravity along -z.
struct FrameUpdate {
  TimeNs t = 0;
  bool has_pose = false;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();  // world-frame velocity of the body
  Vec3 b_g = Vec3::Zero(), b_a = Vec3::Zero();
  // With FrameCallbackOptions::covariance: the pose's 6x6 marginal covariance, order
  // (x, y, z, rx, ry, rz), position and rotation both as perturbations in the world frame
  // (T = Exp(d) T_est, split as dt_w and dphi_w), false when the back-end gave none.
  bool has_covariance = false;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  // (also computed, once, when pipeline.pose_covariance is on)
  std::string status;    // initializing | tracking | lost | diverged
  bool restart = false;  // the estimator restarted after this frame
  int failures = 0, segments = 1;
  size_t frames_processed = 0, frames_with_pose = 0;
  FrontendStats frontend;
  double backend_ms = 0.0;
  // With FrameCallbackOptions::landmarks: the window's landmarks seen by >= 3 frames.
  std::vector<Vec3> landmarks;
};
struct FrameCallbackOptions {
  bool covariance = false;  // Estimator::latestPoseCovariance each frame (~1-10 ms)
  bool landmarks = false;
};
using FrameCallback = std::function<void(const FrameUpdate&)>;

using Mat6 = Eigen::Matrix<double, 6, 6>;

struct RunResult {
  std::vector<StampedPose> trajectory;  // body in world, one per frame with a pose
  // With pipeline.pose_covariance: one per trajectory pose, the pose's 6x6 marginal
  // covariance in (x, y, z, rx, ry, rz), both perturbations in the (stitched) world frame:
  // p = p_est + dp, R = Exp(dtheta) R_est; NaN where the back-end gave none.
  std::vector<Mat6> trajectory_cov;
  size_t frames_total = 0;      // frames the dataset offers (after start/max limits)
  size_t frames_processed = 0;  // frames that went through the front-end
  size_t frames_with_pose = 0;
  size_t frames_lost = 0;  // processed frames without a pose (initializing or lost)
  int failures = 0;        // restarts after tracking loss
  std::vector<std::string> failure_reasons;
  int segments = 0;            // stitched segments (restarts from scratch + 1)
  int continued_restarts = 0;  // restarts that continued from the last state (no new segment)
  bool interrupted = false;    // stopped early (Ctrl-C, or `error`): the outputs are partial
  std::string error;           // the exception that stopped the run ("" if none)
  bool success = false;        // poses for >= success_min_ratio of the frames, not interrupted
  // Back-end counts summed over the segments (zero-velocity test, outliers) and the
  // ground-truth-free divergence verdict built from them and the trajectory (health.hpp).
  HealthInputs backend_health;
  RunHealth health;
  std::string init_method;    // "standstill" | "moving" | "" (never initialized)
  double init_time_s = -1.0;  // seconds of data from the first frame to the first pose
  // Camera-IMU time offset (s, t_imu = t_cam + offset): the dataset's known offset (applied
  // to the image stamps), the back-end's online estimate on top of it, and that estimate's
  // history (time, value) once a second. time_offset_estimated: backend.time_offset.estimate.
  bool time_offset_estimated = false;
  double time_offset_known_s = 0.0;
  double time_offset_s = 0.0;
  double right_trigger_offset_s = 0.0;  // the right camera's estimated delay after the left
  std::vector<std::pair<double, double>> time_offset_history;
  double wall_s = 0.0;
  double peak_memory_mib = 0.0;
  FrontendStats frontend;  // accumulated counts
  TimerRegistry timers;    // "frontend.*", "backend.*", "pipeline.frame"
  std::vector<std::string> dataset_warnings;
  std::vector<FrameRecord> frame_log;  // one per processed frame, in order
  // The back-end's sparse map: every landmark's last window estimate (world frame of the
  // stitched trajectory), by feature id.
  std::unordered_map<int64_t, Vec3> landmarks;
  // With mapping.enabled: the uncertainty-aware Gaussian map of the mapped frames.
  std::shared_ptr<GaussianMapper> mapper;
  int mapped_frames = 0;
};

class Runner {
 public:
  Runner(const SystemConfig& cfg, const RigCalibration& rig);
  // SEA-RAFT for frontend.stereo.matcher / frontend.temporal.tracker "searaft": installed by
  // the application when gvio/learned is built (the pipeline never includes LibTorch).
  void setLearned(LearnedMatcherFactory stereo, LearnedFlowFactory temporal) {
    learned_stereo_ = std::move(stereo);
    learned_temporal_ = std::move(temporal);
  }
  // Called on the back-end thread after every frame (keep it short: it delays the next).
  void setFrameCallback(FrameCallback cb, FrameCallbackOptions options = {}) {
    frame_callback_ = std::move(cb);
    frame_callback_options_ = options;
  }
  // Runs to the end of the dataset or until *stop becomes true. An exception from the
  // reader, the front-end or the back-end ends the run early: the result holds what was done,
  // with `interrupted` and `error` set (configuration errors still throw, before any work).
  RunResult run(DatasetReader& reader, const std::atomic<bool>* stop = nullptr);

 private:
  Frontend makeFrontend() const;  // with the learned matcher/flow when configured
  SystemConfig cfg_;
  RigCalibration rig_;
  LearnedMatcherFactory learned_stereo_;
  LearnedFlowFactory learned_temporal_;
  FrameCallback frame_callback_;
  FrameCallbackOptions frame_callback_options_;
};

}  // namespace gvio
