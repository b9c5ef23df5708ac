#pragma once
// Run health without ground truth: is the trajectory plausibly right, or clearly broken?
// `success` stays the paper's definition (poses for >= 90% of the frames); a run can succeed
// by that measure and still have diverged, which is what this reports (docs/pipeline.md).
//
// Diverged when any of
//   * the estimator diverged or produced NaN (a restart with that reason),
//   * the trajectory's speed (finite differences of consecutive poses) exceeds max_speed_mps,
//   * its acceleration (differences of those speeds) exceeds max_accel_mps2 (a jump),
//   * at least max_static_violations frames passed the back-end's zero-velocity test (quiet
//     IMU, still image) while the estimate moved faster than backend.zupt.max_static_speed:
//     the sensors say "standing", the estimate says "moving" (drift).
// Warning: restarts for tracking loss or sensor gaps (the trajectory is stitched); IMU samples
// that never overlap the frames or start more than a second after the first one.
// no_poses: frames were processed but none got a pose (the reasons say why when the IMU
// explains it).
#include <string>
#include <vector>

#include "gvio/eval/ate.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio {

struct HealthConfig {
  double max_speed_mps = 10.0;
  double max_accel_mps2 = 50.0;  // ~5 g
  int max_static_violations = 3;
  double max_relative_ate = 0.05;  // with ground truth: ATE RMSE / path length
};

// What the back-end saw, summed over all segments of a run.
struct HealthInputs {
  long static_frames = 0;
  long static_speed_violations = 0;
  double max_static_speed = 0.0;
  long outliers_dropped = 0;
  int failures = 0;
  int continued_restarts = 0;  // of the failures: continued from the last state (not stitched)
  std::vector<std::string> failure_reasons;
  // Coverage, from the runner: frames with a pose among the processed ones, and where the IMU
  // and the frames lie in time (ns; -1: none seen). Zero frames_processed: not checked.
  size_t frames_processed = 0;
  size_t frames_with_pose = 0;
  long imu_samples = 0;
  TimeNs imu_first_t = -1, imu_last_t = -1, frame_first_t = -1, frame_last_t = -1;
};

struct RunHealth {
  std::string status = "ok";  // "ok" | "warning" | "diverged" | "no_poses"
  bool diverged = false;
  std::vector<std::string> reasons;
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
  int nonfinite_poses = 0;
  int diverged_restarts = 0;
  HealthInputs backend;
  HealthConfig config;  // the thresholds used
  // With ground truth (has_ground_truth): ATE against the path length. Reported beside the
  // ground-truth-free verdict, never part of it.
  bool has_ground_truth = false;
  double ate_rmse_m = 0.0, ate_max_m = 0.0, gt_path_m = 0.0, relative_ate = 0.0;
  bool ground_truth_ok = true;  // relative_ate <= max_relative_ate
};

RunHealth assessHealth(const std::vector<StampedPose>& trajectory, const HealthInputs& backend,
                       const HealthConfig& cfg, const AteResult* ate = nullptr);

}  // namespace gvio
