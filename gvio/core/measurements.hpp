#pragma once
// Plain measurement types shared by the modules (no OpenCV): an IMU sample (the readers'
// output, the preintegrator's input) and the front-end's per-frame observations (the
// back-end's visual input): every tracked feature with its left (and optional right) pixel
// observation and their 2x2 covariances (px^2).
// Paper eq. 1-3 and 8: KLT observations carry Sigma_obs; learned/dense right matches carry
// Sigma_pro = Sigma_obs + lambda * sigma_hat^2 * I.
#include <cstdint>
#include <string>
#include <vector>

#include "gvio/core/lie.hpp"
#include "gvio/core/time.hpp"

namespace gvio {

struct ImuSample {
  TimeNs t = 0;
  Vec3 gyro = Vec3::Zero();   // rad/s, IMU frame
  Vec3 accel = Vec3::Zero();  // m/s^2 specific force, IMU frame
};

// False for IMU values no sensor produces (|w| > 1000 rad/s, |a| > 10000 m/s^2): readers
// skip such samples with a warning, like NaN ones.
inline bool imuPlausible(const Vec3& gyro, const Vec3& accel) {
  return gyro.allFinite() && accel.allFinite() && gyro.norm() <= 1e3 && accel.norm() <= 1e4;
}

// What makes a sample unusable, "" if nothing: "with NaN/inf values" or "with implausible
// values (...)" (readers say "<stream>: samples <this>, skipped").
inline std::string imuSampleProblem(const ImuSample& s) {
  if (!s.gyro.allFinite() || !s.accel.allFinite()) return "with NaN/inf values";
  if (!imuPlausible(s.gyro, s.accel))
    return "with implausible values (|w| > 1000 rad/s or |a| > 10000 m/s^2)";
  return "";
}

// Where the right-image observation came from.
enum class StereoSource : uint8_t {
  kNone = 0,      // no right observation
  kTemporal = 1,  // tracked frame to frame in the right stream (KLT)
  kKlt = 2,       // new left feature matched left->right by KLT
  kDense = 3,     // classical dense matcher (DIS flow)
  kLearned = 4,   // SEA-RAFT
};

struct FeatureObservation {
  int64_t id = -1;       // stable across frames while tracked
  int track_length = 1;  // frames this feature has been tracked in the left stream
  Vec2 uv_left = Vec2::Zero();
  Mat2 cov_left = Mat2::Identity();
  bool has_right = false;
  Vec2 uv_right = Vec2::Zero();
  Mat2 cov_right = Mat2::Identity();
  StereoSource right_source = StereoSource::kNone;
  double uncertainty = -1.0;  // normalized sigma_hat in [0,1] of the right match; -1 if none
  // Image velocities (px/s) by differences to the previous frame's observation (backward)
  // and to the next one's (forward, once that frame arrived); filled by the back-end
  // (Estimator), which corrects observations for the camera-IMU time offset.
  bool has_velocity = false;  // backward
  bool has_forward = false;
  Vec2 vel_left = Vec2::Zero();
  Vec2 vel_right = Vec2::Zero();
  Vec2 fwd_left = Vec2::Zero();
  Vec2 fwd_right = Vec2::Zero();
};

struct FrameObservations {
  TimeNs t = 0;
  int frame_index = 0;
  std::vector<FeatureObservation> features;
};

}  // namespace gvio
