#include "gvio/sim/world.hpp"

#include <algorithm>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "gvio/sim/rng.hpp"

namespace gvio::sim {
namespace {

using V3f = Eigen::Vector3f;

V3f toF(const Vec3& v) { return v.cast<float>(); }

// Lambertian shading of each face of a box under one fixed light; `inward` for the room.
void shadeFaces(Box* b, const Vec3& light, double ambient, bool inward) {
  for (int f = 0; f < 6; ++f) {
    Vec3 n = Vec3::Zero();
    n[f / 2] = (f % 2) ? 1.0 : -1.0;
    if (inward) n = -n;
    b->shade[f] = static_cast<float>(ambient + (1.0 - ambient) * std::max(0.0, n.dot(light)));
  }
}

// Extents (w, h) of face f of a box with size s, in texture coordinates.
std::pair<double, double> faceSize(const Vec3& s, int f) {
  const int a = f / 2;
  if (a == 0) return {s.y(), s.z()};
  if (a == 1) return {s.x(), s.z()};
  return {s.x(), s.y()};
}

struct Builder {
  World* w;
  Rng rng;
  double texel;
  int texture(TextureKind k, double wm, double hm, double texel_m) {
    w->textures.push_back(makeTexture(k, wm, hm, texel_m, &rng));
    return static_cast<int>(w->textures.size()) - 1;
  }
  // Gives every face of b its own texture, drawn from `kinds`.
  void textureBox(Box* b, const std::vector<TextureKind>& kinds, double texel_m) {
    const Vec3 s = (b->hi - b->lo).cast<double>();
    for (int f = 0; f < 6; ++f) {
      const auto [fw, fh] = faceSize(s, f);
      b->texture[f] =
          texture(kinds[rng.uniformInt(0, static_cast<int>(kinds.size()) - 1)], fw, fh, texel_m);
    }
  }
};

double horizontalDistance(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  const double dx = std::max({lo.x() - p.x(), 0.0, p.x() - hi.x()});
  const double dy = std::max({lo.y() - p.y(), 0.0, p.y() - hi.y()});
  return std::hypot(dx, dy);
}

bool clearOf(const std::vector<Vec3>& pts, const Vec3& lo, const Vec3& hi, double clearance) {
  for (const Vec3& p : pts)
    if (horizontalDistance(p, lo, hi) < clearance) return false;
  return true;
}

bool overlapsAny(const std::vector<Box>& boxes, const Vec3& lo, const Vec3& hi, double gap) {
  for (const Box& b : boxes) {
    const Vec3 blo = b.lo.cast<double>(), bhi = b.hi.cast<double>();
    if ((lo.array() < bhi.array() + gap).all() && (hi.array() > blo.array() - gap).all())
      return true;
  }
  return false;
}

Aabb boundsOf(const std::vector<Vec3>& pts) {
  Aabb b{pts.front(), pts.front()};
  for (const Vec3& p : pts) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

// Layout of a room: the hall and where to fly.
struct RoomLayout {
  Aabb room, flight;
};
RoomLayout roomLayout(uint64_t seed, const std::vector<Vec3>& path, bool fit) {
  Rng rng = Rng::derive(seed, 0x726f6f6dULL);
  RoomLayout L;
  if (fit && !path.empty()) {
    L.flight = boundsOf(path);
    const Vec3 m(rng.uniform(2.5, 4.0), rng.uniform(2.5, 4.0), 0.0);
    L.room.lo = L.flight.lo - m;
    L.room.hi = L.flight.hi + m;
    L.room.lo.z() = std::min(0.0, L.flight.lo.z() - 0.6);
    L.room.hi.z() = std::max(L.flight.hi.z() + 1.5, L.room.lo.z() + 4.0);
    return L;
  }
  const double lx = rng.uniform(10, 20), ly = rng.uniform(10, 20), h = rng.uniform(4, 7);
  L.room = Aabb{Vec3(-lx / 2, -ly / 2, 0), Vec3(lx / 2, ly / 2, h)};
  L.flight = Aabb{Vec3(-lx / 2 + 2.5, -ly / 2 + 2.5, 0.8),
                  Vec3(lx / 2 - 2.5, ly / 2 - 2.5, std::min(h - 1.2, 2.8))};
  return L;
}

struct StreetLayout {
  double width, x0, x1, ground_z;
  Aabb flight;
};
StreetLayout streetLayout(uint64_t seed, const std::vector<Vec3>& path, bool fit) {
  Rng rng = Rng::derive(seed, 0x73747265ULL);
  StreetLayout L;
  if (fit && !path.empty()) {
    L.flight = boundsOf(path);
    L.width =
        std::max(14.0, 2.0 * std::max(std::abs(L.flight.lo.y()), std::abs(L.flight.hi.y())) + 7.0);
    L.x0 = L.flight.lo.x() - 40.0;
    L.x1 = L.flight.hi.x() + 40.0;
    L.ground_z = std::min(0.0, L.flight.lo.z() - 1.0);
    return L;
  }
  L.width = rng.uniform(14, 22);
  const double len = rng.uniform(100, 160);
  L.x0 = -len / 2;
  L.x1 = len / 2;
  L.ground_z = 0.0;
  L.flight =
      Aabb{Vec3(L.x0 + 15, -L.width / 2 + 3.5, 1.2), Vec3(L.x1 - 15, L.width / 2 - 3.5, 4.5)};
  return L;
}

void buildRoom(World* w, uint64_t seed, const std::vector<Vec3>& path, const WorldOptions& o) {
  const RoomLayout L = roomLayout(seed, path, o.fit_to_path);
  Builder b{w, Rng::derive(seed, 0x74657874ULL), o.texel_m};
  Rng place = Rng::derive(seed, 0x706c6163ULL);
  const Vec3 light = Vec3(0.3, 0.2, 1.0).normalized();
  w->has_room = true;
  w->room.lo = toF(L.room.lo);
  w->room.hi = toF(L.room.hi);
  shadeFaces(&w->room, light, 0.6, true);
  const Vec3 s = L.room.size();
  const std::vector<TextureKind> walls = {TextureKind::kBricks, TextureKind::kPosters,
                                          TextureKind::kNoise,  TextureKind::kChecker,
                                          TextureKind::kText,   TextureKind::kPosters};
  for (int f = 0; f < 4; ++f) {
    const auto [fw, fh] = faceSize(s, f);
    // The first wall always has posters on a plain wall: an honest low-texture area.
    const TextureKind k = f == 0 ? TextureKind::kPosters : walls[b.rng.uniformInt(0, 5)];
    w->room.texture[f] = b.texture(k, fw, fh, o.texel_m);
  }
  w->room.texture[4] = b.texture(TextureKind::kTiles, s.x(), s.y(), o.texel_m);
  w->room.texture[5] = b.texture(b.rng.uniform() < 0.5 ? TextureKind::kPlain : TextureKind::kNoise,
                                 s.x(), s.y(), 2.0 * o.texel_m);
  const std::vector<TextureKind> crate = {TextureKind::kNoise, TextureKind::kChecker,
                                          TextureKind::kText, TextureKind::kBricks,
                                          TextureKind::kPlain};
  auto place_box = [&](Vec3 size, bool near_wall) {
    for (int attempt = 0; attempt < 60; ++attempt) {
      Vec3 lo(place.uniform(L.room.lo.x() + 0.05, L.room.hi.x() - size.x() - 0.05),
              place.uniform(L.room.lo.y() + 0.05, L.room.hi.y() - size.y() - 0.05), L.room.lo.z());
      if (near_wall) {  // push against one of the walls
        const int side = place.uniformInt(0, 3);
        if (side == 0) lo.x() = L.room.lo.x() + place.uniform(0.05, 0.6);
        if (side == 1) lo.x() = L.room.hi.x() - size.x() - place.uniform(0.05, 0.6);
        if (side == 2) lo.y() = L.room.lo.y() + place.uniform(0.05, 0.6);
        if (side == 3) lo.y() = L.room.hi.y() - size.y() - place.uniform(0.05, 0.6);
      }
      const Vec3 hi = lo + size;
      if (!clearOf(path, lo, hi, o.clearance) || overlapsAny(w->boxes, lo, hi, 0.1)) continue;
      Box box;
      box.lo = toF(lo);
      box.hi = toF(hi);
      shadeFaces(&box, light, 0.6, false);
      b.textureBox(&box, crate, o.texel_m);
      w->boxes.push_back(box);
      return;
    }
  };
  const int n_boxes = 10 + place.uniformInt(0, 10);
  for (int i = 0; i < n_boxes; ++i) {
    place_box(Vec3(place.uniform(0.4, 2.0), place.uniform(0.4, 2.0), place.uniform(0.4, 2.2)),
              place.uniform() < 0.7);
  }
  const int n_pillars = 2 + place.uniformInt(0, 4);
  for (int i = 0; i < n_pillars; ++i) {
    const double p = place.uniform(0.35, 0.6);
    place_box(Vec3(p, p, s.z()), false);
  }
}

void buildStreet(World* w, uint64_t seed, const std::vector<Vec3>& path, const WorldOptions& o) {
  const StreetLayout L = streetLayout(seed, path, o.fit_to_path);
  Builder b{w, Rng::derive(seed, 0x74657874ULL), o.texel_m};
  Rng place = Rng::derive(seed, 0x706c6163ULL);
  const Vec3 sun = Vec3(0.4, 0.3, 0.85).normalized();
  const double gz = L.ground_z, hw = L.width / 2;
  w->has_ground = true;
  w->ground_z = static_cast<float>(gz);
  w->ground_texture = b.texture(TextureKind::kAsphalt, 20.0, 20.0, o.texel_m);
  w->ground_shade = static_cast<float>(0.45 + 0.55 * sun.z());
  w->sky_brightness = 0.92f;
  auto add = [&](const Vec3& lo, const Vec3& hi, const std::vector<TextureKind>& kinds,
                 double texel_m) -> Box& {
    Box box;
    box.lo = toF(lo);
    box.hi = toF(hi);
    shadeFaces(&box, sun, 0.45, false);
    b.textureBox(&box, kinds, texel_m);
    w->boxes.push_back(box);
    return w->boxes.back();
  };
  for (int side = -1; side <= 1; side += 2) {
    // Kerb and pavement: 3 m wide, 15 cm high.
    const double y_in = side * (hw - 3.0), y_out = side * hw;
    add(Vec3(L.x0 - 20, std::min(y_in, y_out), gz),
        Vec3(L.x1 + 20, std::max(y_in, y_out), gz + 0.15), {TextureKind::kTiles}, 2.0 * o.texel_m);
    for (double x = L.x0 - 20; x < L.x1 + 20;) {  // buildings
      const double bw = place.uniform(6, 20), bh = place.uniform(8, 25),
                   set = place.uniform(0, 1.2);
      const double y0 = side * (hw + set), y1 = side * (hw + set + 12.0);
      Box& house = add(Vec3(x, std::min(y0, y1), gz), Vec3(x + bw, std::max(y0, y1), gz + bh),
                       {TextureKind::kNoise, TextureKind::kPlain}, 5.0 * o.texel_m);
      // The street-facing face gets a facade (face 2 = y lo faces +y side's street, etc.).
      const int face = side > 0 ? 2 : 3;
      house.texture[face] = b.texture(TextureKind::kFacade, bw, bh, 2.0 * o.texel_m);
      x += bw + (place.uniform() < 0.2 ? place.uniform(2, 6) : 0.0);
    }
    for (double x = L.x0 + place.uniform(0, 8); x < L.x1; x += place.uniform(8, 15)) {  // poles
      const Vec3 lo(x, side * (hw - 2.5) - 0.075, gz);
      const Vec3 hi = lo + Vec3(0.15, 0.15, place.uniform(3.5, 6.0));
      if (clearOf(path, lo, hi, o.clearance))
        add(lo, hi, {TextureKind::kChecker, TextureKind::kNoise}, o.texel_m);
    }
    for (double x = L.x0 + place.uniform(0, 6); x < L.x1;) {  // parked cars, vans, bins
      const double len = place.uniform(3.5, 5.0), wid = place.uniform(1.6, 2.0);
      const double yc = side * (hw - 3.0 - 0.3 - wid / 2);
      const Vec3 lo(x, yc - wid / 2, gz), hi(x + len, yc + wid / 2, gz + place.uniform(1.3, 2.0));
      if (place.uniform() < 0.7 && clearOf(path, lo, hi, o.clearance))
        add(lo, hi, {TextureKind::kNoise, TextureKind::kText, TextureKind::kChecker}, o.texel_m);
      x += len + place.uniform(0.8, 6.0);
    }
  }
}

}  // namespace

SceneKind parseSceneKind(const std::string& name) {
  if (name == "room") return SceneKind::kRoom;
  if (name == "street") return SceneKind::kStreet;
  throw std::invalid_argument("unknown scene '" + name + "' (room|street)");
}

std::string toString(SceneKind kind) { return kind == SceneKind::kRoom ? "room" : "street"; }

Aabb sceneFlightBox(SceneKind kind, uint64_t seed) {
  if (kind == SceneKind::kRoom) return roomLayout(seed, {}, false).flight;
  return streetLayout(seed, {}, false).flight;
}

World makeWorld(SceneKind kind, uint64_t seed, const std::vector<Vec3>& keep_clear,
                const WorldOptions& options) {
  World w;
  w.kind = kind;
  w.seed = seed;
  if (kind == SceneKind::kRoom) {
    buildRoom(&w, seed, keep_clear, options);
    const RoomLayout L = roomLayout(seed, keep_clear, options.fit_to_path);
    w.flight_box = L.flight;
    w.extent = L.room;
  } else {
    buildStreet(&w, seed, keep_clear, options);
    w.flight_box = streetLayout(seed, keep_clear, options.fit_to_path).flight;
    w.extent = Aabb{w.flight_box.lo, w.flight_box.hi};
    for (const Box& b : w.boxes) {
      w.extent.lo = w.extent.lo.cwiseMin(b.lo.cast<double>());
      w.extent.hi = w.extent.hi.cwiseMax(b.hi.cast<double>());
    }
  }
  std::ostringstream d;
  const Vec3 e = w.extent.size();
  d << toString(kind) << " " << e.x() << " x " << e.y() << " x " << e.z() << " m, "
    << w.boxes.size() << " objects, " << w.textures.size() << " textures";
  w.description = d.str();
  w.finalize();
  return w;
}

void World::finalize() {
  nodes.clear();
  box_order.resize(boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) box_order[i] = static_cast<int>(i);
  if (boxes.empty()) return;
  // Median split on the longest axis of the centres, leaves of <= 2 boxes.
  std::function<int(int, int)> build = [&](int first, int count) -> int {
    Node n;
    n.lo = V3f::Constant(1e30f);
    n.hi = V3f::Constant(-1e30f);
    for (int i = first; i < first + count; ++i) {
      n.lo = n.lo.cwiseMin(boxes[box_order[i]].lo);
      n.hi = n.hi.cwiseMax(boxes[box_order[i]].hi);
    }
    const int id = static_cast<int>(nodes.size());
    nodes.push_back(n);
    if (count <= 2) {
      nodes[id].first = first;
      nodes[id].count = count;
      return id;
    }
    int axis = 0;
    (n.hi - n.lo).maxCoeff(&axis);
    auto mid = box_order.begin() + first + count / 2;
    std::nth_element(
        box_order.begin() + first, mid, box_order.begin() + first + count, [&](int a, int b) {
          return boxes[a].lo[axis] + boxes[a].hi[axis] < boxes[b].lo[axis] + boxes[b].hi[axis];
        });
    const int l = build(first, count / 2);
    const int r = build(first + count / 2, count - count / 2);
    nodes[id].left = l;
    nodes[id].right = r;
    return id;
  };
  build(0, static_cast<int>(boxes.size()));
}

namespace {

// Which face of box b the ray enters, and the surface coordinates there.
void boxFaceHit(const Box& b, const V3f& o, const V3f& d, const V3f& inv_d, float t, RayHit* hit) {
  int axis = 0;
  float best = -1e30f;
  for (int a = 0; a < 3; ++a) {
    const float ta = std::min((b.lo[a] - o[a]) * inv_d[a], (b.hi[a] - o[a]) * inv_d[a]);
    if (ta > best) {
      best = ta;
      axis = a;
    }
  }
  const int face = 2 * axis + (d[axis] > 0 ? 0 : 1);
  const V3f p = o + t * d - b.lo;
  hit->t = t;
  hit->surface = b.texture[face];
  hit->shade = b.shade[face];
  hit->u = axis == 0 ? p.y() : p.x();
  hit->v = axis == 2 ? p.y() : p.z();
  hit->cos_incidence = std::abs(d[axis]);
  hit->axis = axis;
}

// Where the ray leaves the room (seen from inside), if before *best: updates *best and *hit.
// One version for both intersect() (V3f rays, through .data()) and intersectCandidates().
inline void roomExitHit(const Box& room, const float* o, const float* d, const float* inv,
                        float* best, RayHit* hit) {
  const float* lo = room.lo.data();
  const float* hi = room.hi.data();
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0f) continue;
    const float ta = ((d[a] > 0 ? hi[a] : lo[a]) - o[a]) * inv[a];
    if (ta < *best) {
      *best = ta;
      axis = a;
    }
  }
  if (axis >= 0) {
    const int face = 2 * axis + (d[axis] > 0 ? 1 : 0);
    const float p[3] = {o[0] + *best * d[0] - lo[0], o[1] + *best * d[1] - lo[1],
                        o[2] + *best * d[2] - lo[2]};
    hit->t = *best;
    hit->surface = room.texture[face];
    hit->shade = room.shade[face];
    hit->u = axis == 0 ? p[1] : p[0];
    hit->v = axis == 2 ? p[1] : p[2];
    hit->cos_incidence = std::abs(d[axis]);
    hit->axis = axis;
  }
}

// The hit on the entry face (normal along `axis`) of candidate box b at distance t.
inline void candidateFaceHit(const Box& b, const float* o, const float* d, float t, int axis,
                             RayHit* hit) {
  const float *bo = o, *bd = d;
  float ol[3], dl[3];
  if (b.rotated) {
    b.toLocal(o, d, ol, dl);
    bo = ol;
    bd = dl;
  }
  const int face = 2 * axis + (bd[axis] > 0 ? 0 : 1);
  const float* lo = b.lo.data();
  const float p[3] = {bo[0] + t * bd[0] - lo[0], bo[1] + t * bd[1] - lo[1],
                      bo[2] + t * bd[2] - lo[2]};
  hit->t = t;
  hit->surface = b.texture[face];
  hit->shade = b.shade[face];
  hit->u = axis == 0 ? p[1] : p[0];
  hit->v = axis == 2 ? p[1] : p[2];
  hit->cos_incidence = std::abs(bd[axis]);
  hit->axis = axis;
}

}  // namespace

RayHit World::intersect(const V3f& o, const V3f& d, float t_max,
                        const std::vector<Box>* extra) const {
  RayHit hit;
  float best = t_max;
  const V3f inv_d = d.cwiseInverse();
  if (has_room) roomExitHit(room, o.data(), d.data(), inv_d.data(), &best, &hit);
  if (has_ground && d.z() < 0.0f) {
    const float t = (ground_z - o.z()) * inv_d.z();
    if (t > 0.0f && t < best) {
      best = t;
      hit.t = t;
      hit.surface = ground_texture;
      hit.shade = ground_shade;
      hit.u = o.x() + t * d.x();
      hit.v = o.y() + t * d.y();
      hit.cos_incidence = -d.z();
    }
  }
  const Box* best_box = nullptr;
  float best_box_t = best;
  auto test_box = [&](const Box& b) {
    float tn, tf = best_box_t;
    bool hit_box;
    if (b.rotated) {
      V3f ol, dl;
      b.toLocal(o.data(), d.data(), ol.data(), dl.data());
      hit_box = rayBox(ol, dl.cwiseInverse(), b.lo, b.hi, &tn, &tf);
    } else {
      hit_box = rayBox(o, inv_d, b.lo, b.hi, &tn, &tf);
    }
    if (hit_box && tn > 1e-5f && tn < best_box_t) {
      best_box_t = tn;
      best_box = &b;
    }
  };
  if (!nodes.empty()) {
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes[stack[--top]];
      float tn, tf = best_box_t;
      if (!rayBox(o, inv_d, n.lo, n.hi, &tn, &tf)) continue;
      if (n.left < 0) {
        for (int i = n.first; i < n.first + n.count; ++i) test_box(boxes[box_order[i]]);
      } else {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
  }
  if (extra)
    for (const Box& b : *extra) test_box(b);
  if (best_box && best_box->rotated) {
    V3f ol, dl;
    best_box->toLocal(o.data(), d.data(), ol.data(), dl.data());
    boxFaceHit(*best_box, ol, dl, dl.cwiseInverse(), best_box_t, &hit);
  } else if (best_box) {
    boxFaceHit(*best_box, o, d, inv_d, best_box_t, &hit);
  }
  return hit;
}

RayHit World::intersectCandidates(const float* o, const float* d, const Box* const* cand,
                                  int n) const {
  RayHit hit;
  float best = 1e4f;
  const float inv[3] = {1.0f / d[0], 1.0f / d[1], 1.0f / d[2]};
  if (has_room) roomExitHit(room, o, d, inv, &best, &hit);
  if (has_ground && d[2] < 0.0f) {
    const float t = (ground_z - o[2]) * inv[2];
    if (t > 0.0f && t < best) {
      best = t;
      hit.t = t;
      hit.surface = ground_texture;
      hit.shade = ground_shade;
      hit.u = o[0] + t * d[0];
      hit.v = o[1] + t * d[1];
      hit.cos_incidence = -d[2];
    }
  }
  const Box* best_box = nullptr;
  int best_axis = 0;
  for (int k = 0; k < n; ++k) {
    const float* lo = cand[k]->lo.data();
    const float* hi = cand[k]->hi.data();
    const float *bo = o, *binv = inv;  // the ray in the box's frame
    float ol[3], dl[3], il[3];
    if (cand[k]->rotated) {  // a moving body: the slab test in its own frame
      cand[k]->toLocal(o, d, ol, dl);
      for (int a = 0; a < 3; ++a) il[a] = 1.0f / dl[a];
      bo = ol;
      binv = il;
    }
    float t0 = 0.0f, t1 = best;
    int axis = 0;
    bool miss = false;
    for (int a = 0; a < 3; ++a) {
      float ta = (lo[a] - bo[a]) * binv[a], tb = (hi[a] - bo[a]) * binv[a];
      if (ta > tb) std::swap(ta, tb);
      if (ta > t0) {
        t0 = ta;
        axis = a;
      }
      t1 = tb < t1 ? tb : t1;
      if (t0 > t1) {
        miss = true;
        break;
      }
    }
    if (!miss && t0 > 1e-5f && t0 < best) {
      best = t0;
      best_box = cand[k];
      best_axis = axis;
    }
  }
  if (best_box) candidateFaceHit(*best_box, o, d, best, best_axis, &hit);
  return hit;
}

}  // namespace gvio::sim
