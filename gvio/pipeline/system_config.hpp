#pragma once
// The whole system's configuration: one struct per module, bound under its prefix, plus the
// pipeline's own settings. `bindSystemConfig` is the one place where keys are defined.
#include <string>
#include <vector>

#include "gvio/backend/backend_config.hpp"
#include "gvio/core/config.hpp"
#include "gvio/frontend/frontend_config.hpp"
#include "gvio/io/dataset_config.hpp"
#include "gvio/mapping/mapping_config.hpp"
#include "gvio/pipeline/health.hpp"

namespace gvio {

struct PipelineConfig {
  bool threaded = true;     // front-end and back-end on two threads (false: sequential)
  int queue_capacity = 4;   // frames buffered between the two threads
  int prefetch_frames = 4;  // frames read and decoded ahead on a reader thread (0: none)
  bool realtime = false;    // pace frames at their timestamps (as a live sensor would)
  int max_frames = 0;       // stop after this many frames (0: all)
  int start_frame = 0;      // skip this many frames at the start
  bool progress = true;     // progress line on stderr
  bool gyro_prior = true;   // hand the front-end the gyro-integrated rotation prior
  // The prior of frame k uses the gyro bias the back-end had after frame k - this, in both
  // modes: threaded runs are then deterministic and equal to sequential ones. With
  // queue_capacity + 2 or more the front-end never waits for the back-end.
  int gyro_bias_lag_frames = 6;
  // Recovery: when tracking is lost the estimator restarts and a new segment begins.
  int lost_min_features = 8;  // fewer stereo features than this for `lost_frames` frames
  int lost_frames = 10;
  double max_time_gap_s = 0.5;  // a larger gap between frames (or IMU) forces a restart
  // After a tracking loss (estimator lost, too few stereo features) the new window starts at
  // the last state propagated by the IMU, in the same world frame (Estimator::
  // restartFromLatest); divergence, NaN and sensor gaps restart from scratch and are stitched.
  // Off: measured worse than a stitched restart where the view was dominated by a moving body
  // (docs/pipeline.md, Recovery).
  bool restart_continue = false;
  double success_min_ratio = 0.9;  // paper's success rate: poses for >= 90% of the frames
  // Each pose's 6x6 marginal covariance (Estimator::latestPoseCovariance after the frame's
  // solve): trajectory_cov.txt and report.json's "pose_covariance".
  bool pose_covariance = true;
  // Divergence indicators of report.json's "health" (gvio/pipeline/health.hpp), independent
  // of `success` and of ground truth.
  HealthConfig health;
  // With mapping.enabled: a frame joins the map when the camera moved this far (or turned
  // this much) since the last mapped frame, using the back-end's estimate at that frame.
  double map_keyframe_dist_m = 0.25;
  double map_keyframe_angle_deg = 10.0;
};

struct SystemConfig {
  PipelineConfig pipeline;
  FrontendConfig frontend;
  SearaftConfig searaft;
  BackendConfig backend;
  MappingConfig mapping;
  DatasetConfig dataset;  // how the dataset is opened (layout, calibration, bag topics)
};

void bindSystemConfig(ConfigSchema& schema, SystemConfig* cfg);

// A schema bound to *cfg with the preset (if any) and overrides applied, in that order.
// Throws ConfigError naming the file or the override at fault.
ConfigSchema loadSystemConfig(SystemConfig* cfg, const std::string& preset_path,
                              const std::vector<std::string>& overrides);

}  // namespace gvio
