#pragma once
// Synthetic worlds made of axis-aligned boxes (solid objects), an optional enclosing room
// (seen from inside) and an optional infinite ground plane, each face carrying a procedural
// texture in metric surface coordinates. Deterministic in the seed.
#include <cstdint>
#include <string>
#include <vector>

#include "gvio/sim/texture.hpp"
#include "gvio/sim/trajectory.hpp"

namespace gvio::sim {

enum class SceneKind { kRoom, kStreet };
SceneKind parseSceneKind(const std::string& name);  // "room" | "street"
std::string toString(SceneKind kind);

// Face index f = 2 * axis + (1 if the face is at the box's `hi` side). Texture coordinates on a
// face: axis x -> (y, z), axis y -> (x, z), axis z -> (x, y), measured from the box's `lo`.
struct Box {
  Eigen::Vector3f lo, hi;
  int texture[6] = {0, 0, 0, 0, 0, 0};
  float shade[6] = {1, 1, 1, 1, 1, 1};  // Lambertian factor of each face (fixed light)
  // Rotating bodies (moving bodies only, never in World::boxes): lo/hi, faces and texture
  // coordinates are in the body's own frame, placed at `centre` with orientation R_w_o (world
  // <- body). Rays are transformed into that frame; static boxes keep the axis-aligned path.
  bool rotated = false;
  Eigen::Matrix3f R_w_o = Eigen::Matrix3f::Identity();
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  // Centre of [lo, hi] in the world frame.
  Eigen::Vector3f worldCentre() const {
    const Eigen::Vector3f c = 0.5f * (lo + hi);
    return rotated ? Eigen::Vector3f(centre + R_w_o * c) : c;
  }
  // The ray o + t d in the box's own frame (o, d unchanged when not rotated).
  void toLocal(const float* o, const float* d, float* ol, float* dl) const {
    const float v[3] = {o[0] - centre[0], o[1] - centre[1], o[2] - centre[2]};
    for (int a = 0; a < 3; ++a) {  // R^T: column a of R_w_o
      ol[a] = R_w_o(0, a) * v[0] + R_w_o(1, a) * v[1] + R_w_o(2, a) * v[2];
      dl[a] = R_w_o(0, a) * d[0] + R_w_o(1, a) * d[1] + R_w_o(2, a) * d[2];
    }
  }
};

struct RayHit {
  float t = 0.0f;    // distance along the unit ray
  int surface = -1;  // -1: nothing (sky); else texture index
  float shade = 1.0f;
  float u = 0.0f, v = 0.0f;  // surface coordinates (m)
  float cos_incidence = 1.0f;
  int axis = 2;  // axis of the face's normal; the normal faces the ray (-sign(d[axis]))
};

struct World {
  SceneKind kind = SceneKind::kRoom;
  uint64_t seed = 0;
  std::vector<Texture> textures;
  std::vector<Box> boxes;  // solid objects
  bool has_room = false;
  Box room;  // seen from inside (faces shade/texture as for boxes)
  bool has_ground = false;
  float ground_z = 0.0f;
  int ground_texture = 0;
  float ground_shade = 1.0f;
  float sky_brightness = 0.9f;  // albedo x shade of the sky (street)
  Aabb flight_box;              // where trajectories may fly (away from surfaces)
  Aabb extent;                  // bounding box of the geometry (without the infinite ground)
  std::string description;

  // Internal acceleration structure over `boxes` (built by finalize()).
  struct Node {
    Eigen::Vector3f lo, hi;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // leaf: range in box_order
  };
  std::vector<Node> nodes;
  std::vector<int> box_order;

  // Builds the BVH; call after editing `boxes`.
  void finalize();
  // Nearest intersection of the ray o + t d (d unit), t in (t_min, t_max). Also tests the
  // `extra` boxes (moving bodies at this instant). Thread-safe (const).
  RayHit intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_max = 1e4f,
                   const std::vector<Box>* extra = nullptr) const;
  // Same against the room, the ground and only the `n` listed boxes (the renderer's per-tile
  // candidates). o, d: 3 floats each.
  RayHit intersectCandidates(const float* o, const float* d, const Box* const* boxes, int n) const;
};

struct WorldOptions {
  double texel_m = 0.01;   // texture resolution of surfaces seen from near
  double clearance = 0.9;  // objects keep this horizontal distance from `keep_clear` points
  // false: the layout (room size, street width) is drawn from the seed and `keep_clear` only
  // moves objects off the path; true: the layout is fitted around keep_clear's bounding box
  // with a margin (rendering along a recorded trajectory).
  bool fit_to_path = false;
};

// The flight box of the seed's layout (what makeTrajectory should fly in), without building
// textures: generate the trajectory with it, then build the world with keep_clear = path.
Aabb sceneFlightBox(SceneKind kind, uint64_t seed);

// room: a hall 10-20 m across (EuRoC machine hall / Vicon room) with floor, walls, ceiling,
// boxes and pillars. street: ground, kerbs, building facades on both sides of a street along
// world x, poles, parked objects, open sky.
World makeWorld(SceneKind kind, uint64_t seed, const std::vector<Vec3>& keep_clear = {},
                const WorldOptions& options = {});

// Slab test of a ray against [lo, hi] (inv_d = 1 / d componentwise). Returns the entry
// distance in *t_near and the exit in *t_far.
inline bool rayBox(const Eigen::Vector3f& o, const Eigen::Vector3f& inv_d,
                   const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float* t_near,
                   float* t_far) {
  float t0 = 0.0f, t1 = *t_far;
  for (int a = 0; a < 3; ++a) {
    float ta = (lo[a] - o[a]) * inv_d[a], tb = (hi[a] - o[a]) * inv_d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = ta > t0 ? ta : t0;
    t1 = tb < t1 ? tb : t1;
    if (t0 > t1) return false;
  }
  *t_near = t0;
  *t_far = t1;
  return true;
}

}  // namespace gvio::sim
