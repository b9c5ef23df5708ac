#pragma once
// The visual front-end (paper Sec. "Hybrid Learned-Geometric Visual Observation Generation"):
// per stereo frame, (1) temporal tracking k-1 -> k on the left and on the right stream
// independently (eq. 1), (2) FAST grid detection of new left features (eq. 2), (3) stereo
// matching of the new ones (eq. 3-4) through one StereoMatcher, (4) verification by
// uncertainty and epipolar geometry (eq. 6-7), (5) per-observation covariance (eq. 8).
// Deterministic and single-threaded; the pipeline may run it on its own thread.
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/core/timer.hpp"
#include "gvio/frontend/dis_flow.hpp"
#include "gvio/frontend/frontend_config.hpp"
#include "gvio/frontend/grid_detector.hpp"
#include "gvio/frontend/klt_tracker.hpp"
#include "gvio/core/measurements.hpp"
#include "gvio/frontend/stereo_matcher.hpp"
#include "gvio/frontend/stereo_verifier.hpp"
#include "gvio/io/dataset.hpp"

namespace gvio {

// Counters and stage times of one frame; operator+= accumulates (times add up).
struct FrontendStats {
  int frames = 0;
  int tracked_left = 0;     // left features carried over from k-1
  int lost_left = 0;        // left temporal tracks that failed (the feature is dropped)
  int pruned = 0;           // tracked features dropped by the density control (prune_tracked)
  int tracked_right = 0;    // right observations carried over by right-stream tracking
  int lost_right = 0;       // right temporal tracks that failed (only the right obs is dropped)
  int rejected_temporal_right = 0;  // tracked right observations failing the geometric check
  int new_features = 0;
  VerifyCounts stereo;      // stereo matches of this frame: checked, accepted, rejected by stage
  int features = 0;         // features output
  int with_right = 0;       // of which with a right observation
  double detect_ms = 0, temporal_ms = 0, stereo_ms = 0, verify_ms = 0, total_ms = 0;
  FrontendStats& operator+=(const FrontendStats& o);
};

// What happened to every stereo match of the last frame, for drawing.
struct StereoAttempt {
  int64_t id = -1;
  Vec2 uv_left = Vec2::Zero();
  Vec2 uv_right = Vec2::Zero();
  double uncertainty = -1.0;
  double residual = -1.0;  // epipolar residual, -1 if not computed
  MatchVerdict verdict = MatchVerdict::kInvalid;
  bool temporal = false;   // a temporally tracked right observation (geometric check only)
};

struct FrameDebug {
  std::vector<Vec2> prev_uv_left;  // aligned with the output features; NaN for new ones
  std::vector<StereoAttempt> stereo;
};

class Frontend {
 public:
  // `matcher` overrides the one cfg.stereo.matcher names (e.g. the pipeline's SEA-RAFT);
  // otherwise makeStereoMatcher(cfg.stereo.matcher, ...) builds it and may throw.
  // `temporal_flow` is the dense flow of temporal.tracker "dense" (default DIS) or
  // "searaft" (required then: gvio/learned provides it).
  Frontend(const FrontendConfig& cfg, const StereoCalibration& calib,
           std::unique_ptr<StereoMatcher> matcher = nullptr,
           std::unique_ptr<DenseFlow> temporal_flow = nullptr);

  // Processes one stereo frame (CV_8UC1 images of the calibrated size). R_ck_ckm1 is the
  // optional gyro prior: rotation of left-camera points from frame k-1 to frame k.
  // Throws std::invalid_argument on images of the wrong type or size.
  FrameObservations process(const StereoFrame& frame,
                            const std::optional<Mat3>& R_ck_ckm1 = std::nullopt);

  const FrontendStats& lastStats() const { return last_; }
  const FrontendStats& totalStats() const { return total_; }
  const FrameDebug& lastDebug() const { return debug_; }
  const TimerRegistry& timers() const { return timers_; }
  const FrontendConfig& config() const { return cfg_; }
  const StereoMatcher& matcher() const { return *matcher_; }

 private:
  struct Track {
    int64_t id = -1;
    int length = 1;
    Vec2 uv_l = Vec2::Zero();
    Vec2 prev_uv_l = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
    Mat2 cov_l = Mat2::Identity();
    bool has_right = false;
    Vec2 uv_r = Vec2::Zero();
    Mat2 cov_r = Mat2::Identity();
    StereoSource source = StereoSource::kNone;
    double uncertainty = -1.0;
    int stereo_fails = 0;  // consecutive frames whose stereo match of this feature failed
  };

  void checkImages(const StereoFrame& frame) const;
  void trackTemporal(const StereoFrame& frame, const std::optional<Mat3>& R, FrontendStats* st);
  void trackTemporalKlt(const std::optional<Mat3>& R, FrontendStats* st);
  void trackTemporalDense(const StereoFrame& frame, FrontendStats* st);
  void pruneTracked(FrontendStats* st);
  void verifyTemporalRight(FrontendStats* st);
  void detectNew(const StereoFrame& frame, FrontendStats* st);
  void matchStereo(const StereoFrame& frame, FrontendStats* st);
  Mat2 covariance(double uncertainty) const;
  FrameObservations output(const StereoFrame& frame, FrontendStats* st);

  FrontendConfig cfg_;
  StereoCalibration calib_;
  Mat3 R_c1_c0_ = Mat3::Identity();
  GridDetector detector_;
  std::unique_ptr<StereoMatcher> matcher_;
  StereoVerifier verifier_;
  std::unique_ptr<DenseFlow> temporal_flow_;  // only for temporal.tracker dense | searaft

  std::vector<Track> tracks_;
  int64_t next_id_ = 0;
  bool have_prev_ = false;
  cv::Mat prev_left_, prev_right_;
  Pyramid prev_pyr_l_, prev_pyr_r_, pyr_l_, pyr_r_;
  int frames_ = 0;

  FrontendStats last_, total_;
  FrameDebug debug_;
  TimerRegistry timers_;
};

}  // namespace gvio
