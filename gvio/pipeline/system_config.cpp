#include "gvio/pipeline/system_config.hpp"

// The configuration keys as a table: one s.add(key, &field, doc, range) per parameter. The
// duplicates tool pairs these lines by shape with the other modules' tables; they are data.
namespace gvio {

void bindSystemConfig(ConfigSchema& s, SystemConfig* c) {
  PipelineConfig& p = c->pipeline;
  s.add("pipeline.threaded", &p.threaded,
        "run the front-end and back-end on two threads joined by a bounded queue");
  s.add("pipeline.queue_capacity", &p.queue_capacity, "frames buffered between the threads",
        Range::between(1, 10000));
  s.add("pipeline.prefetch_frames", &p.prefetch_frames,
        "frames read and decoded ahead on a reader thread, overlapping image decoding with "
        "tracking (0: read in the front-end's thread)",
        Range::between(0, 10000));
  s.add("pipeline.realtime", &p.realtime, "pace frames at their timestamps like a live sensor");
  s.add("pipeline.max_frames", &p.max_frames, "stop after this many frames (0: all)",
        Range::atLeast(0));
  s.add("pipeline.start_frame", &p.start_frame, "skip this many frames at the start",
        Range::atLeast(0));
  s.add("pipeline.progress", &p.progress, "print a progress line on stderr");
  s.add("pipeline.gyro_prior", &p.gyro_prior,
        "predict feature positions from the gyro-integrated rotation");
  s.add("pipeline.gyro_bias_lag_frames", &p.gyro_bias_lag_frames,
        "the gyro prior of frame k uses the bias estimated after frame k - this (both modes: "
        "threaded runs are deterministic; >= queue_capacity + 2: the front-end never waits)",
        Range::between(1, 10000));
  s.add("pipeline.lost_min_features", &p.lost_min_features,
        "tracking is lost below this many stereo features (for lost_frames frames)",
        Range::between(0, 100000));
  s.add("pipeline.lost_frames", &p.lost_frames, "consecutive poor frames that declare loss",
        Range::between(1, 100000));
  s.add("pipeline.max_time_gap_s", &p.max_time_gap_s,
        "a longer gap between frames or IMU samples restarts the estimator (s)", Range::above(0));
  s.add("pipeline.restart_continue", &p.restart_continue,
        "after a tracking loss, restart from the last state propagated by the IMU (same world "
        "frame) instead of re-initializing and stitching");
  s.add("pipeline.success_min_ratio", &p.success_min_ratio,
        "a run succeeds if it has poses for at least this fraction of its frames",
        Range::between(0, 1));
  s.add("pipeline.pose_covariance", &p.pose_covariance,
        "compute each pose's 6x6 covariance (trajectory_cov.txt; one linearization and "
        "Cholesky of the window a frame)");
  s.add("pipeline.health.max_speed_mps", &p.health.max_speed_mps,
        "report health: diverged when the trajectory moves faster than this (m/s)",
        Range::above(0));
  s.add("pipeline.health.max_accel_mps2", &p.health.max_accel_mps2,
        "report health: diverged when consecutive poses imply a larger acceleration (jump) "
        "(m/s^2)",
        Range::above(0));
  s.add("pipeline.health.max_static_violations", &p.health.max_static_violations,
        "report health: diverged when this many frames move faster than "
        "backend.zupt.max_static_speed while IMU and images say static",
        Range::atLeast(1));
  s.add("pipeline.health.max_relative_ate", &p.health.max_relative_ate,
        "report health, with ground truth only: ATE RMSE / path length above this is reported "
        "as ground_truth.ok = false (not part of success or the ground-truth-free verdict)",
        Range::above(0));
  s.add("pipeline.map_keyframe_dist_m", &p.map_keyframe_dist_m,
        "mapping: a frame is mapped after the camera moved this far since the last one (m)",
        Range::atLeast(0));
  s.add("pipeline.map_keyframe_angle_deg", &p.map_keyframe_angle_deg,
        "mapping: ... or turned this much (deg)", Range::between(0, 360));
  bindFrontendConfig(s, &c->frontend, "frontend");
  bindSearaftConfig(s, &c->searaft, "searaft");
  bindBackendConfig(s, &c->backend);
  bindMappingConfig(s, &c->mapping, "mapping");
  bindDatasetConfig(s, &c->dataset, "dataset");
}

ConfigSchema loadSystemConfig(SystemConfig* cfg, const std::string& preset_path,
                              const std::vector<std::string>& overrides) {
  ConfigSchema schema;
  bindSystemConfig(schema, cfg);
  if (!preset_path.empty()) schema.loadYamlFile(preset_path);
  for (const auto& o : overrides) schema.applyOverride(o);
  return schema;
}

}  // namespace gvio
