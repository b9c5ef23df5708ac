#pragma once
// Initialization of the stereo-inertial estimator.
//  * Standstill: accelerometer and gyro std below thresholds over a window -> gravity gives
//    roll/pitch (yaw = 0), the mean gyro is the gyro bias, v = 0.
//  * Moving: the stereo-triangulated (metric) structure of the first frames gives their
//    relative poses (3D-3D alignment, then a vision-only bundle adjustment); the gyro bias
//    is solved from the rotation residuals of the preintegrations and gravity plus all
//    velocities from the linear visual-inertial alignment (no scale: stereo is metric).
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "gvio/backend/preintegration.hpp"
#include "gvio/core/calibration.hpp"
#include "gvio/core/measurements.hpp"

namespace gvio {

// Rotation R_w_b with R_w_b * f_b parallel to +z (specific force at rest points up) and
// zero yaw (ZYX convention).
Mat3 gravityAlignedRotation(const Vec3& accel_b);
// Removes the yaw (ZYX) of R.
Mat3 removeYaw(const Mat3& R);

struct StandstillResult {
  bool ok = false;
  double gyro_std = 0.0, accel_std = 0.0;  // largest per-axis std
  Vec3 mean_gyro = Vec3::Zero(), mean_accel = Vec3::Zero();
  Mat3 R_w_b = Mat3::Identity();
};
StandstillResult detectStandstill(const std::vector<ImuSample>& samples, double max_gyro_std,
                                  double max_accel_std);

// Median left-image displacement (px) of the features (by id) two frames share, 0 when they
// share none; `shared` receives their number. Robust to moving objects on fewer than half of
// the tracks (the mean is not: one body crossing a still camera makes it several pixels).
double medianImageMotionPx(const FrameObservations& a, const FrameObservations& b,
                           int* shared = nullptr);
double medianImageMotionPx(const std::unordered_map<int64_t, FeatureObservation>& a,
                           const std::unordered_map<int64_t, FeatureObservation>& b,
                           int* shared = nullptr);

// Stereo triangulation of one observation in its frame's left camera (closestRayPoints of
// gvio/core/triangulation.hpp): unit bearing and the depth along it (distance from the camera
// center). False when either pixel cannot be unprojected, the rays are parallel or diverge,
// or the right reprojection error exceeds max_err_px.
bool triangulateObservation(const StereoCalibration& stereo, const FeatureObservation& obs,
                            Vec3* bearing_c0, double* depth, double max_err_px);

// Closed-form rigid alignment (Horn/Umeyama, no scale): T with a_i ~= T * b_i, weighted.
SE3 alignPoints(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                const std::vector<double>& w);

// Relative body poses T_b0_bk of the frames from stereo structure alone. False when a pair
// of consecutive frames shares too few triangulated features.
bool estimateStereoPoses(const StereoCalibration& stereo,
                         const std::vector<FrameObservations>& frames, int min_features,
                         double max_err_px, std::vector<SE3>* T_b0_bk);

// Gyro bias from the rotations R_b0_bk and the preintegrations between consecutive frames
// (re-integrated at the returned bias).
Vec3 solveGyroBias(const std::vector<SE3>& T_b0_bk, std::vector<ImuPreintegrator>* preints);

struct AlignmentResult {
  bool ok = false;
  Vec3 g_b0 = Vec3::Zero();      // gravity in the first body frame (rescaled to |g|)
  double g_norm_raw = 0.0;       // |g| of the unconstrained solution
  std::vector<Vec3> v_b0;        // velocities of every frame in the first body frame
};
// Linear alignment: p_j - p_i = v_i dt + g dt^2/2 + R_i dp_ij and v_j - v_i = g dt + R_i dv_ij,
// solved for v_0..v_n-1 and g, then g rescaled to `gravity` and the velocities re-solved.
AlignmentResult alignVisualInertial(const std::vector<SE3>& T_b0_bk,
                                    const std::vector<ImuPreintegrator>& preints,
                                    double gravity);

}  // namespace gvio
