#pragma once
// Scoring a Gaussian map: rendered image quality at given poses, distance of the map to the
// true surface and calibration of the propagated covariances (fraction of true points inside
// their 95% ellipsoid), both against the simulator's per-frame true depth (gvio/sim/truth.hpp
// format, read by the caller).
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gvio/core/camera.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/mapping/gaussian_map.hpp"
#include "gvio/mapping/gaussian_mapper.hpp"

namespace gvio {

// Pose at time t by interpolation (linear position, slerp rotation) between the two
// neighbouring poses; false if t is outside the trajectory or the neighbours are more than
// max_gap_s apart. traj must be sorted by time.
bool interpolatePose(const std::vector<StampedPose>& traj, TimeNs t, SE3* T_w_b,
                     double max_gap_s = 0.1);

// The true scene seen by one frame's left camera.
struct FrameTruth {
  SE3 T_w_c0;
  cv::Mat depth;  // CV_32F z in camera 0, 0 = nothing (gvio/sim/truth.hpp)
};

struct SurfaceErrorStats {
  int total = 0;      // map entries
  int evaluated = 0;  // those with a valid true depth at their projection
  double mean_m = 0.0, median_m = 0.0, rmse_m = 0.0;
  // The same over the half of the evaluated entries with the smallest propagated covariance
  // (trace of Lambda^-1): what knowing the uncertainty buys when it is used to select points.
  // Uncertainty mode only (the baselines carry no per-point uncertainty); 0 otherwise.
  double mean_certain_half_m = 0.0, median_certain_half_m = 0.0;
};

// For each map entry: its mean projected into the left camera of the keyframe that created it;
// the error is the distance along that ray to the true surface, |z - z_true| |p_c| / z.
SurfaceErrorStats surfaceError(const GaussianMap& map, const std::map<int, FrameTruth>& truth,
                               const CameraModel& cam);

struct CoverageStats {
  int evaluated = 0;
  double inside_95 = 0.0;  // fraction with d^2 <= chi2_3(0.95) = 7.8147 (ideal 0.95)
  double median_d2 = 0.0;  // ideal chi2_3 median 2.366
  // Factor by which the covariances would have to be scaled for exactly 95% coverage.
  double scale_for_95 = 0.0;
};

// Coverage of the per-keyframe (unfused) triangulated points: the true point is the left
// pixel's ray at the true depth; d^2 = (p - p_true)^T Sigma^-1 (p - p_true) with Sigma the
// propagated covariance, or iso_sigma_m^2 I when iso_sigma_m > 0 (the isotropic baseline).
CoverageStats ellipsoidCoverage(const std::vector<KeyframePoints>& keyframes,
                                const std::map<int, FrameTruth>& truth, const CameraModel& cam,
                                double iso_sigma_m = 0.0);
// The same in pieces, for callers that do not keep the points: appends, per point with a
// valid true depth, d^2 under the propagated covariance to *d2 and |p - p_true|^2 to *e2.
void appendCoverageTerms(const KeyframePoints& kf, const cv::Mat& depth, const CameraModel& cam,
                         std::vector<double>* d2, std::vector<double>* e2);
CoverageStats coverageFromSquaredDistances(const std::vector<double>& d2);

}  // namespace gvio
