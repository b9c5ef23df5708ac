#pragma once
// Smooth 6-DoF trajectories for the simulator: a uniform cubic B-spline for the position and a
// cumulative cubic B-spline on SO(3) for the orientation (Kim et al. SIGGRAPH 1995; derivatives
// as in Sommer et al., "Efficient Derivative Computation for Cumulative B-Splines on Lie Groups",
// CVPR 2020). Both are C2, so velocity, acceleration and angular velocity are continuous and
// given in closed form: the IMU synthesized from them is exact, not a finite difference.
#include <cstdint>
#include <string>
#include <vector>

#include "gvio/core/lie.hpp"
#include "gvio/core/time.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio::sim {

// Axis-aligned box [lo, hi] (world frame, metres).
struct Aabb {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  Vec3 size() const { return hi - lo; }
  Vec3 center() const { return 0.5 * (lo + hi); }
  bool contains(const Vec3& p, double margin = 0.0) const {
    return (p.array() >= lo.array() + margin).all() && (p.array() <= hi.array() - margin).all();
  }
};

// Everything the trajectory knows at one instant. Body = IMU frame (EuRoC).
struct KinematicState {
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();      // velocity of the body origin in world
  Vec3 a_w = Vec3::Zero();      // its acceleration in world (gravity not included)
  Vec3 omega_b = Vec3::Zero();  // angular velocity in body: R^T dR/dt = hat(omega_b)
  Vec3 alpha_b = Vec3::Zero();  // d(omega_b)/dt
};

class SplineTrajectory {
 public:
  SplineTrajectory() = default;
  // Control points p_i and R_i at knot spacing dt_s; the spline is defined on
  // [t_begin_s, t_begin_s + (n - 3) * dt_s] (times in seconds relative to origin()).
  SplineTrajectory(double t_begin_s, double dt_s, std::vector<Vec3> positions,
                   std::vector<Mat3> rotations, TimeNs origin_ns = 0);

  // Evaluates at t seconds after origin(); t is clamped into [beginSec(), endSec()].
  KinematicState evaluate(double t_s) const;
  KinematicState at(TimeNs t_ns) const { return evaluate(toSec(t_ns)); }
  SE3 pose(double t_s) const { return evaluate(t_s).T_w_b; }

  TimeNs origin() const { return origin_ns_; }
  void setOrigin(TimeNs origin_ns) { origin_ns_ = origin_ns; }
  double toSec(TimeNs t_ns) const { return nsToSec(t_ns - origin_ns_); }
  TimeNs toNs(double t_s) const { return origin_ns_ + secToNs(t_s); }
  double beginSec() const { return t_begin_; }
  double endSec() const;
  double knotSpacing() const { return dt_; }
  const std::vector<Vec3>& positions() const { return pos_; }
  const std::vector<Mat3>& rotations() const { return rot_; }
  bool empty() const { return pos_.size() < 4; }

 private:
  double t_begin_ = 0.0;
  double dt_ = 1.0;
  std::vector<Vec3> pos_;
  std::vector<Mat3> rot_;
  std::vector<Vec3> delta_;  // delta_[i] = Log(R_{i-1}^T R_i), delta_[0] unused
  TimeNs origin_ns_ = 0;
};

enum class MotionPreset { kSlow, kMedium, kFast };
MotionPreset parseMotionPreset(const std::string& name);  // "slow" | "medium" | "fast"
std::string toString(MotionPreset preset);

struct MotionTargets {
  double mean_speed = 0.8;        // m/s over the moving part
  double max_angular_rate = 1.0;  // rad/s (peak |omega|)
};
MotionTargets motionTargets(MotionPreset preset);

struct TrajectoryStats {
  double mean_speed = 0.0;  // m/s, after the standstill
  double max_speed = 0.0;
  double max_angular_rate = 0.0;  // rad/s
  double max_accel = 0.0;         // m/s^2, without gravity
  double length = 0.0;            // m
};
// Sampled at `step_s` over [t0_s, t1_s].
TrajectoryStats trajectoryStats(const SplineTrajectory& traj, double t0_s, double t1_s,
                                double step_s = 0.01);

// A drone-like flight: random waypoints (control points) inside `flight_box`, camera looking
// roughly horizontally with yaw changes, pitch/roll a few degrees; standing still for
// `standstill_s` from t = 0 (exactly: position and orientation constant, zero derivatives),
// then C2-smoothly moving until at least `duration_s + 1` s (margin for motion blur).
// Time scale and yaw amplitude are tuned so the mean speed and peak angular rate match the
// preset's targets (within ~10%). Deterministic in `seed`.
SplineTrajectory makeTrajectory(MotionPreset preset, uint64_t seed, double duration_s,
                                const Aabb& flight_box, double standstill_s = 2.0);

// Least-squares C2 fit through recorded poses (positions: linear least squares with a
// second-difference penalty `smoothing`; orientations: control rotations sampled from the
// slerp-interpolated input at the knots). Time origin = first pose's stamp. Covers the input
// from its first stamp for `duration_s` seconds (<= 0: all). Throws std::invalid_argument on
// fewer than 4 poses or non-increasing stamps.
SplineTrajectory fitTrajectory(const std::vector<StampedPose>& poses, double duration_s = 0.0,
                               double knot_spacing_s = 0.1, double smoothing = 1e-3);

// The rotation R_w_b of a level "drone" heading `yaw` (camera looking horizontally along yaw
// for EuRoC's rig, whose body x points up and body z forward), pitched down by `pitch`
// (positive looks down) and rolled by `roll`.
Mat3 droneAttitude(double yaw, double pitch, double roll);

}  // namespace gvio::sim
