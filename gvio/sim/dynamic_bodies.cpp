#include "gvio/sim/dynamic_bodies.hpp"

#include <algorithm>
#include <cmath>

#include "gvio/sim/rng.hpp"

namespace gvio::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Horizontal forward direction of cam0 at t and the direction to its right (world).
void groundFrame(const SplineTrajectory& traj, const SE3& T_b_c0, double t, Vec3* fwd, Vec3* side) {
  const SE3 T_w_c = traj.pose(t) * T_b_c0;
  Vec3 f = T_w_c.rotation().col(2);
  f.z() = 0;
  *fwd = f.norm() > 1e-6 ? Vec3(f.normalized()) : Vec3::UnitX();
  *side = Vec3(-fwd->y(), fwd->x(), 0.0);
}

Vec3 randomUnit(Rng* rng) {
  Vec3 v(rng->normal(), rng->normal(), rng->normal());
  return v.norm() > 1e-12 ? Vec3(v.normalized()) : Vec3::UnitZ();
}

// Body frame with x along `dir` (horizontal) and z up.
Mat3 alongHorizontal(const Vec3& dir) {
  Mat3 R;
  R.col(0) = dir.normalized();
  R.col(2) = Vec3::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}

// Does the body stay >= 0.3 m from the camera centre while it is rendered?
bool clearOfCamera(const MovingBody& b, const SplineTrajectory& traj, const SE3& T_b_c0,
                   double duration_s) {
  const double t0 = std::max(0.0, b.t_cross - b.window());
  const double t1 = std::min(duration_s + 0.3, b.t_cross + b.window());
  for (double t = t0; t <= t1; t += 0.02) {
    if (distanceToBox(b.boxAt(t), (traj.pose(t) * T_b_c0).translation()) < 0.3) return false;
  }
  return true;
}

// One draw of body i of n (ordinary or large) crossing at a random moment of its slot.
MovingBody drawBody(Rng* rng, bool large, int i, int n, double strength,
                    const SplineTrajectory& traj, const SE3& T_b_c0, double duration_s) {
  MovingBody b;
  b.large = large;
  b.t_cross = duration_s * (i + (large ? rng->uniform(0.3, 0.7) : rng->uniform(0.2, 0.8))) / n;
  Vec3 fwd, side;
  groundFrame(traj, T_b_c0, b.t_cross, &fwd, &side);
  const Vec3 cam = (traj.pose(b.t_cross) * T_b_c0).translation();
  const double sign = rng->uniform() < 0.5 ? -1.0 : 1.0;
  if (large) {
    b.centre0 = cam + rng->uniform(1.6, 2.2) * fwd;
    b.velocity = sign * rng->uniform(0.6, 1.0) * side;
    b.half_size = Vec3(rng->uniform(2.0, 3.0), rng->uniform(0.4, 0.75), rng->uniform(1.2, 1.7));
    b.omega_w = (rng->uniform() < 0.5 ? -1.0 : 1.0) * rng->uniform(0.05, 0.12) * Vec3::UnitZ();
  } else {
    b.centre0 = cam + rng->uniform(2.0, 5.0) * fwd;
    b.velocity = sign * rng->uniform(0.6, 1.6) * side;
    b.half_size = Vec3(rng->uniform(0.25, 0.6), rng->uniform(0.25, 0.6), rng->uniform(0.4, 0.9));
    b.omega_w = strength * rng->uniform(0.5, 2.0) * randomUnit(rng);
  }
  b.R0 = alongHorizontal(b.velocity);
  return b;
}

void textureBody(MovingBody* b, Rng* rng, World* world) {
  const std::vector<TextureKind> kinds = {TextureKind::kChecker, TextureKind::kText,
                                          TextureKind::kNoise, TextureKind::kBricks};
  const Vec3 s = 2.0 * b->half_size;
  for (int f = 0; f < 6; ++f) {
    const int a = f / 2;  // face axis: texture extents as in World's face convention
    const double w = b->large ? (a == 0 ? s.y() : s.x()) : 2.0;
    const double h = b->large ? (a == 2 ? s.y() : s.z()) : 2.0;
    world->textures.push_back(makeTexture(kinds[rng->uniformInt(0, 3)], w, h, 0.01, rng));
    b->texture[f] = static_cast<int>(world->textures.size()) - 1;
  }
}

}  // namespace

SE3 MovingBody::pose(double t) const {
  const double dt = t - t_cross;
  return SE3(so3::exp(dt * omega_w) * R0, centre0 + dt * velocity);
}

Box MovingBody::boxAt(double t) const {
  const SE3 T = pose(t);
  Box box;
  box.rotated = true;
  box.lo = (-half_size).cast<float>();
  box.hi = half_size.cast<float>();
  box.R_w_o = T.rotation().cast<float>();
  box.centre = T.translation().cast<float>();
  for (int f = 0; f < 6; ++f) {
    box.texture[f] = texture[f];
    box.shade[f] = 0.65f + 0.07f * f;
  }
  return box;
}

double distanceToBox(const Box& b, const Vec3& p) {
  Vec3 q = p;
  if (b.rotated) q = b.R_w_o.cast<double>().transpose() * (p - b.centre.cast<double>());
  const Vec3 lo = b.lo.cast<double>(), hi = b.hi.cast<double>();
  const Vec3 d = (lo - q).cwiseMax(q - hi).cwiseMax(Vec3::Zero());
  return d.norm();
}

std::vector<MovingBody> makeMovingBodies(double strength, uint64_t seed,
                                         const SplineTrajectory& traj, const SE3& T_b_c0,
                                         double duration_s, World* world) {
  std::vector<MovingBody> out;
  if (!(strength > 0.0)) return out;
  Rng rng = Rng::derive(seed, 0x64796e61ULL);
  const int n = std::max(1, static_cast<int>(std::lround(duration_s / 10.0 * (1 + 5 * strength))));
  const int n_large =
      strength >= 0.9 ? std::max(1, static_cast<int>(std::lround(duration_s / 15.0))) : 0;
  for (int kind = 0; kind < 2; ++kind) {
    const bool large = kind == 1;
    for (int i = 0; i < (large ? n_large : n); ++i) {
      for (int attempt = 0; attempt < 12; ++attempt) {
        MovingBody b =
            drawBody(&rng, large, i, large ? n_large : n, strength, traj, T_b_c0, duration_s);
        if (!clearOfCamera(b, traj, T_b_c0, duration_s)) continue;
        textureBody(&b, &rng, world);
        out.push_back(b);
        break;
      }
    }
  }
  return out;
}

namespace {

// Floor and the top of the scene (ceiling in the room, 4 m over the ground in the street).
void verticalSpan(const World& w, double* floor_z, double* top_z) {
  if (w.has_room) {
    *floor_z = w.room.lo.z();
    *top_z = w.room.hi.z();
  } else {
    *floor_z = w.has_ground ? w.ground_z : w.extent.lo.z();
    *top_z = *floor_z + 4.0;
  }
}

// Smallest horizontal distance from the camera centre's path to the box [lo, hi].
double closestPass(const SplineTrajectory& traj, const SE3& T_b_c0, double duration_s,
                   const Vec3& lo, const Vec3& hi) {
  double best = 1e30;
  for (double t = 0.0; t <= duration_s + 0.3; t += 0.01) {
    const Vec3 p = (traj.pose(t) * T_b_c0).translation();
    const double dx = std::max({lo.x() - p.x(), 0.0, p.x() - hi.x()});
    const double dy = std::max({lo.y() - p.y(), 0.0, p.y() - hi.y()});
    best = std::min(best, std::hypot(dx, dy));
  }
  return best;
}

}  // namespace

std::vector<NearObject> addNearObjects(double strength, double t0, double t1, uint64_t seed,
                                       const SplineTrajectory& traj, const SE3& T_b_c0,
                                       double duration_s, World* world) {
  std::vector<NearObject> out;
  const double a = std::max(t0, 0.5), b = std::min(t1, duration_s - 0.5);
  if (!(strength > 0.0) || b <= a) return out;
  Rng rng = Rng::derive(seed, 0x6e656172ULL);
  const int n = std::max(1, static_cast<int>(std::lround((b - a) / 10.0 * (2 + 4 * strength))));
  double floor_z, top_z;
  verticalSpan(*world, &floor_z, &top_z);
  const std::vector<TextureKind> kinds = {TextureKind::kNoise, TextureKind::kChecker,
                                          TextureKind::kText, TextureKind::kBricks};
  for (int i = 0; i < n; ++i) {
    const double t = a + (b - a) * (i + rng.uniform(0.2, 0.8)) / n;
    const SE3 T_w_c = traj.pose(t) * T_b_c0;
    for (int attempt = 0; attempt < 30; ++attempt) {
      const double z = rng.uniform(0.35, 0.7), ang = rng.uniform(-25.0, 25.0) * kDeg;
      const Vec3 p = T_w_c * Vec3(z * std::tan(ang), 0.0, z);
      const bool pole = rng.uniform() < 0.5;
      const double half = pole ? rng.uniform(0.04, 0.1) : rng.uniform(0.15, 0.3);
      const double top = pole ? top_z : std::min(top_z, p.z() + rng.uniform(0.2, 0.8));
      const Vec3 lo(p.x() - half, p.y() - half, floor_z), hi(p.x() + half, p.y() + half, top);
      if (closestPass(traj, T_b_c0, duration_s, lo, hi) < 0.3) continue;
      Box box;
      box.lo = lo.cast<float>();
      box.hi = hi.cast<float>();
      for (int f = 0; f < 6; ++f) {
        const Vec3 s = hi - lo;
        const double fw = f / 2 == 0 ? s.y() : s.x(), fh = f / 2 == 2 ? s.y() : s.z();
        world->textures.push_back(makeTexture(kinds[rng.uniformInt(0, 3)], fw, fh, 0.004, &rng));
        box.texture[f] = static_cast<int>(world->textures.size()) - 1;
        box.shade[f] = 0.6f + 0.08f * f;
      }
      world->boxes.push_back(box);
      out.push_back({t, static_cast<int>(world->boxes.size()) - 1, z});
      break;
    }
  }
  return out;
}

}  // namespace gvio::sim
