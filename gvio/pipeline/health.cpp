#include "gvio/pipeline/health.hpp"

#include <cmath>
#include <cstdio>

namespace gvio {
namespace {

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), f, a, b);
  return buf;
}

double pathLength(const std::vector<StampedPose>& poses) {
  double len = 0.0;
  for (size_t k = 1; k < poses.size(); ++k)
    len += (poses[k].T_w_b.translation() - poses[k - 1].T_w_b.translation()).norm();
  return len;
}

// Data that cannot give poses: IMU outside the images' time span, or starting late, and the
// fraction of frames without a pose. Not "diverged" (nothing is wrong with the estimate).
void coverageReasons(const HealthInputs& in, RunHealth* h) {
  if (in.frames_processed == 0) return;
  std::vector<std::string> why;
  const auto sec = [](TimeNs t) { return nsToSec(t); };
  if (in.imu_samples == 0) {
    why.push_back("no IMU samples reached the estimator");
  } else if (in.imu_last_t < in.frame_first_t || in.imu_first_t > in.frame_last_t) {
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "IMU stamps [%.6f, %.6f] s never overlap the image stamps [%.6f, %.6f] s "
                  "(wrong units or clock?)",
                  sec(in.imu_first_t), sec(in.imu_last_t), sec(in.frame_first_t),
                  sec(in.frame_last_t));
    why.push_back(buf);
  } else if (in.imu_first_t > in.frame_first_t + secToNs(1.0)) {
    why.push_back(fmt("IMU starts %.2f s after the first image (frames before it get no pose)",
                      sec(in.imu_first_t - in.frame_first_t), 0.0));
  }
  // A low pose ratio alone is `success`'s business (the initialization of a short run already
  // costs 10% of it); the IMU reasons above say why poses are missing, and with none at all
  // the verdict is no_poses.
  if (in.frames_with_pose == 0) {
    why.push_back("no frame got a pose (" + std::to_string(in.frames_processed) +
                  " processed; the estimator never initialized)");
  } else if (!why.empty()) {
    const double ratio = double(in.frames_with_pose) / double(in.frames_processed);
    why.push_back(fmt("poses for %.0f%% of the processed frames", 100.0 * ratio, 0.0) + " (" +
                  std::to_string(in.frames_with_pose) + " of " + std::to_string(in.frames_processed) +
                  ")");
  }
  if (why.empty()) return;
  h->reasons.insert(h->reasons.end(), why.begin(), why.end());
  if (in.frames_with_pose == 0) {
    h->status = "no_poses";
  } else if (h->status == "ok") {
    h->status = "warning";
  }
}

}  // namespace

RunHealth assessHealth(const std::vector<StampedPose>& trajectory, const HealthInputs& backend,
                       const HealthConfig& cfg, const AteResult* ate) {
  RunHealth h;
  h.backend = backend;
  h.config = cfg;
  // Speed and acceleration by finite differences of consecutive poses (the stitched
  // trajectory is continuous across restarts, so a restart is no jump by itself).
  bool have_v = false;
  Vec3 v_prev = Vec3::Zero();
  for (size_t k = 0; k < trajectory.size(); ++k) {
    const Vec3 p = trajectory[k].T_w_b.translation();
    if (!p.allFinite() || !trajectory[k].T_w_b.so3().coeffs().allFinite()) {
      ++h.nonfinite_poses;
      have_v = false;
      continue;
    }
    if (k == 0 || !trajectory[k - 1].T_w_b.translation().allFinite()) continue;
    const double dt = nsToSec(trajectory[k].t - trajectory[k - 1].t);
    if (!(dt > 0.0)) continue;
    const Vec3 v = (p - trajectory[k - 1].T_w_b.translation()) / dt;
    h.max_speed_mps = std::max(h.max_speed_mps, v.norm());
    if (have_v) h.max_accel_mps2 = std::max(h.max_accel_mps2, (v - v_prev).norm() / dt);
    v_prev = v;
    have_v = true;
  }
  for (const auto& r : backend.failure_reasons)
    if (r.find("diverged") != std::string::npos || r.find("NaN") != std::string::npos)
      ++h.diverged_restarts;

  if (h.nonfinite_poses > 0)
    h.reasons.push_back(std::to_string(h.nonfinite_poses) + " non-finite poses");
  if (h.diverged_restarts > 0)
    h.reasons.push_back("estimator diverged " + std::to_string(h.diverged_restarts) + " time(s)");
  if (h.max_speed_mps > cfg.max_speed_mps)
    h.reasons.push_back(fmt("speed %.1f m/s above %.1f m/s", h.max_speed_mps, cfg.max_speed_mps));
  if (h.max_accel_mps2 > cfg.max_accel_mps2)
    h.reasons.push_back(fmt("jump: acceleration %.0f m/s^2 above %.0f m/s^2", h.max_accel_mps2,
                            cfg.max_accel_mps2));
  if (backend.static_speed_violations >= cfg.max_static_violations)
    h.reasons.push_back(fmt("%.0f frames moving (up to %.2f m/s) while IMU and images say static",
                            double(backend.static_speed_violations), backend.max_static_speed));
  h.diverged = !h.reasons.empty();
  if (h.diverged) {
    h.status = "diverged";
  } else if (backend.failures > 0) {
    h.status = "warning";
    const int continued = backend.continued_restarts;
    const int stitched = backend.failures - continued;
    std::vector<std::string> kinds;
    if (stitched > 0) kinds.push_back(std::to_string(stitched) + " stitched");
    if (continued > 0) kinds.push_back(std::to_string(continued) + " continued from the last state");
    std::string why = std::to_string(backend.failures) + " restart(s): " + kinds[0];
    if (kinds.size() > 1) why += ", " + kinds[1];
    h.reasons.push_back(why);
  }
  coverageReasons(backend, &h);
  if (ate && ate->matched > 1) {
    h.has_ground_truth = true;
    h.ate_rmse_m = ate->trans_m.rmse;
    h.ate_max_m = ate->trans_m.max;
    h.gt_path_m = pathLength(ate->gt_matched);
    h.relative_ate = h.gt_path_m > 0.0 ? h.ate_rmse_m / h.gt_path_m : 0.0;
    h.ground_truth_ok = h.gt_path_m > 0.0 ? h.relative_ate <= cfg.max_relative_ate
                                          : h.ate_rmse_m <= cfg.max_relative_ate;
  }
  return h;
}

}  // namespace gvio
