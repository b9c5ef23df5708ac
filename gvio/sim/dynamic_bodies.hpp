#pragma once
// Moving, rotating bodies of the `dynamic` degradation (docs/simulator.md) and the near
// objects of `nearobjects`, both drawn along the camera's path.
#include <cstdint>
#include <vector>

#include "gvio/sim/trajectory.hpp"
#include "gvio/sim/world.hpp"

namespace gvio::sim {

// A box crossing in front of the camera: centre c(t) = centre0 + (t - t_cross) velocity,
// orientation R(t) = Exp((t - t_cross) omega_w) R0 (constant angular velocity, world frame).
struct MovingBody {
  Vec3 centre0 = Vec3::Zero(), velocity = Vec3::Zero();
  Vec3 half_size = Vec3::Zero();  // in the body frame: x along the velocity at t_cross, z up
  Mat3 R0 = Mat3::Identity();
  Vec3 omega_w = Vec3::Zero();  // rad/s
  double t_cross = 0.0;         // s: when it crosses the camera's forward axis
  bool large = false;           // strength >= 0.9: a wall-sized body close by
  int texture[6] = {0, 0, 0, 0, 0, 0};

  SE3 pose(double t) const;   // body -> world at t
  Box boxAt(double t) const;  // rotated box (world placement) at t
  // Seconds around t_cross during which the body is rendered (far away otherwise).
  double window() const { return large ? 8.0 : 6.0; }
};

// Strength s in (0, 1]: duration/10 * (1 + 5 s) bodies (0.5-1.2 m), 2-5 m ahead, moving
// sideways at 0.6-1.6 m/s, spinning at s * U(0.5, 2) rad/s about a random axis; at s >= 0.9
// also max(1, round(duration / 15)) large ones (4-6 m long, 2.4-3.4 m high, 0.8-1.5 m deep)
// crossing 1.6-2.2 m ahead at 0.6-1 m/s, turning about the vertical at 0.05-0.12 rad/s.
// No body comes within 0.3 m of the camera centre while it is rendered (redrawn up to 12
// times, else left out). Adds the bodies' textures to `world`. Deterministic in the seed.
std::vector<MovingBody> makeMovingBodies(double strength, uint64_t seed,
                                         const SplineTrajectory& traj, const SE3& T_b_c0,
                                         double duration_s, World* world);

// Distance from p to the solid box (0 inside).
double distanceToBox(const Box& b, const Vec3& p);

// `nearobjects` at strength s, active on [t0, t1]: max(1, round(span/10 * (2 + 4 s)))
// floor-standing poles (8-20 cm thick, floor to ceiling, or 4 m in the street) and crate
// stacks (0.3-0.6 m wide, up to 0.2-0.8 m above the camera), each centred 0.35-0.7 m in front
// of cam0 at its moment (within 25 deg of the optical axis), so that its disparity on the
// EuRoC rig is > 60 px there (f b / z = 50.4 px m / z), and kept only if the camera centre
// never comes closer than 0.3 m horizontally (redrawn up to 30 times). Appended to
// world->boxes (call before World::finalize()).
struct NearObject {
  double t = 0.0;      // s: the moment it is placed for
  int box = -1;        // index in world->boxes
  double depth = 0.0;  // z of its centre in cam0 at t
};
std::vector<NearObject> addNearObjects(double strength, double t0, double t1, uint64_t seed,
                                       const SplineTrajectory& traj, const SE3& T_b_c0,
                                       double duration_s, World* world);

}  // namespace gvio::sim
