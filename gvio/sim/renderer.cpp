#include "gvio/sim/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

namespace gvio::sim {
namespace {

using V3f = Eigen::Vector3f;

// Bounding cone (axis, cos, sin of half-angle) of the sample rays of pixels [x0,x1)x[y0,y1).
void boundingCone(const CameraRays& r, int x0, int y0, int x1, int y1, float* cone) {
  const int ss = r.supersample * r.supersample;
  x1 = std::min(x1, r.width);
  y1 = std::min(y1, r.height);
  Vec3 axis = Vec3::Zero();
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      for (int j = 0; j < ss; ++j) {
        const float* b = &r.samples[((static_cast<size_t>(y) * r.width + x) * ss + j) * 3];
        axis += Vec3(b[0], b[1], b[2]);
      }
  if (axis.norm() < 1e-9) axis = Vec3::UnitZ();
  axis.normalize();
  double min_cos = 1.0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      if (!r.valid[static_cast<size_t>(y) * r.width + x]) continue;
      for (int j = 0; j < ss; ++j) {
        const float* b = &r.samples[((static_cast<size_t>(y) * r.width + x) * ss + j) * 3];
        min_cos = std::min(min_cos, axis.dot(Vec3(b[0], b[1], b[2])));
      }
    }
  const double half = std::acos(std::clamp(min_cos, -1.0, 1.0)) + 1e-3;  // float slack
  cone[0] = static_cast<float>(axis.x());
  cone[1] = static_cast<float>(axis.y());
  cone[2] = static_cast<float>(axis.z());
  cone[3] = static_cast<float>(std::cos(std::min(half, M_PI / 2)));
  cone[4] = static_cast<float>(std::sin(std::min(half, M_PI / 2)));
}

struct Sphere {
  float c[3], r;
};

// Can the sphere meet the cone from o along axis (world)? Compares angles through cosines:
// angle(v, axis) <= theta + beta with sin(beta) = r / |v| (cone and sphere both convex).
inline bool sphereInCone(const Sphere& s, const float* o, const float* axis, float cos_t,
                         float sin_t) {
  const float v[3] = {s.c[0] - o[0], s.c[1] - o[1], s.c[2] - o[2]};
  const float d2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  if (d2 <= s.r * s.r) return true;
  const float d = std::sqrt(d2);
  const float sb = s.r / d, cb = std::sqrt(1.0f - sb * sb);
  const float cos_sum = cos_t * cb - sin_t * sb;
  return v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2] >= cos_sum * d;
}

// Per-frame constants of Renderer::render.
struct RenderCtx {
  const CameraRays& R;
  const World& world;
  float M[9];  // R_w_c, row-major
  float o[3];  // camera centre in world
  float contrast;
  const SpecularLights* specular;  // null: no highlights
  float specular_gain;
  void rotate(const float* b, float* d) const {
    d[0] = M[0] * b[0] + M[1] * b[1] + M[2] * b[2];
    d[1] = M[3] * b[0] + M[4] * b[1] + M[5] * b[2];
    d[2] = M[6] * b[0] + M[7] * b[1] + M[8] * b[2];
  }
};

// Shades pixels [x0, x1) x [y0, y1) against the tile's candidate boxes: s x s rays per pixel,
// averaged; one more ray through the pixel centre for the depth.
void shadeTile(const RenderCtx& ctx, int x0, int x1, int y0, int y1, const Box* const* cp, int nc,
               cv::Mat* radiance, cv::Mat* depth) {
  const CameraRays& R = ctx.R;
  const World& world_ = ctx.world;
  const float* o = ctx.o;
  const int ss = R.supersample * R.supersample;
  const float inv_ss = 1.0f / ss, inv_s = 1.0f / R.supersample;
  const float contrast = ctx.contrast;
  const std::vector<Texture>& tex = world_.textures;
  const float sky = world_.sky_brightness;
  auto rotate = [&ctx](const float* b, float* d) { ctx.rotate(b, d); };
  for (int y = y0; y < y1; ++y) {
    float* out = radiance->ptr<float>(y);
    float* dout = depth ? depth->ptr<float>(y) : nullptr;
    for (int x = x0; x < x1; ++x) {
      const size_t i = static_cast<size_t>(y) * R.width + x;
      if (!R.valid[i]) {
        out[x] = 0.0f;
        if (dout) dout[x] = 0.0f;
        continue;
      }
      const float ang = R.pixel_angle[i] * inv_s;
      float acc = 0.0f;
      const float* b = &R.samples[i * ss * 3];
      for (int j = 0; j < ss; ++j, b += 3) {
        float d[3];
        rotate(b, d);
        const RayHit h = world_.intersectCandidates(o, d, cp, nc);
        if (h.surface < 0) {
          acc += sky * (0.92f + 0.08f * d[2]);
          continue;
        }
        const Texture& t = tex[h.surface];
        const float foot = h.t * ang / std::max(h.cos_incidence, 0.1f);
        float a = t.sample(h.u, h.v, foot);
        if (contrast != 1.0f) a = t.mean + contrast * (a - t.mean);
        acc += a * h.shade;
        if (ctx.specular && t.gloss > 0.0f) {
          const float p[3] = {o[0] + h.t * d[0], o[1] + h.t * d[1], o[2] + h.t * d[2]};
          acc += specularRadiance(*ctx.specular, p, h.axis, d, ctx.specular_gain * t.gloss);
        }
      }
      out[x] = acc * inv_ss;
      if (dout) {
        const float* c = &R.centres[i * 3];
        float d[3];
        rotate(c, d);
        const RayHit h = world_.intersectCandidates(o, d, cp, nc);
        dout[x] = h.surface < 0 ? 0.0f : h.t * c[2];
      }
    }
  }
}

}  // namespace

CameraRays precomputeRays(const CameraModel& cam, int s) {
  CameraRays r;
  r.width = cam.width();
  r.height = cam.height();
  r.supersample = s;
  const size_t n = static_cast<size_t>(r.width) * r.height;
  r.samples.assign(n * s * s * 3, 0.0f);
  r.centres.assign(n * 3, 0.0f);
  r.pixel_angle.assign(n, 0.0f);
  r.valid.assign(n, 1);
  auto store = [](float* dst, const Vec3& b) {
    dst[0] = static_cast<float>(b.x());
    dst[1] = static_cast<float>(b.y());
    dst[2] = static_cast<float>(b.z());
  };
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      const size_t i = static_cast<size_t>(y) * r.width + x;
      Vec3 b, bx;
      if (!cam.unproject(Vec2(x, y), &b) || !cam.unproject(Vec2(x + 1.0, y), &bx)) {
        r.valid[i] = 0;
        continue;
      }
      store(&r.centres[i * 3], b);
      r.pixel_angle[i] = static_cast<float>(std::acos(std::min(1.0, b.dot(bx))));
      for (int j = 0; j < s * s; ++j) {
        const Vec2 uv(x + ((j % s) + 0.5) / s - 0.5, y + ((j / s) + 0.5) / s - 0.5);
        Vec3 bs;
        if (!cam.unproject(uv, &bs)) bs = b;
        store(&r.samples[(i * s * s + j) * 3], bs);
      }
    }
  }
  r.tiles_x = (r.width + CameraRays::kTile - 1) / CameraRays::kTile;
  r.tiles_y = (r.height + CameraRays::kTile - 1) / CameraRays::kTile;
  r.supers_x = (r.width + CameraRays::kSuper - 1) / CameraRays::kSuper;
  r.supers_y = (r.height + CameraRays::kSuper - 1) / CameraRays::kSuper;
  r.tile_cone.resize(static_cast<size_t>(r.tiles_x) * r.tiles_y * 5);
  r.super_cone.resize(static_cast<size_t>(r.supers_x) * r.supers_y * 5);
  const int T = CameraRays::kTile, S = CameraRays::kSuper;
  for (int ty = 0; ty < r.tiles_y; ++ty)
    for (int tx = 0; tx < r.tiles_x; ++tx)
      boundingCone(r, tx * T, ty * T, tx * T + T, ty * T + T,
                   &r.tile_cone[(static_cast<size_t>(ty) * r.tiles_x + tx) * 5]);
  for (int ty = 0; ty < r.supers_y; ++ty)
    for (int tx = 0; tx < r.supers_x; ++tx)
      boundingCone(r, tx * S, ty * S, tx * S + S, ty * S + S,
                   &r.super_cone[(static_cast<size_t>(ty) * r.supers_x + tx) * 5]);
  return r;
}

Renderer::Renderer(const World& world, const StereoCalibration& rig, int supersample)
    : world_(world) {
  for (int c = 0; c < 2; ++c) rays_[c] = precomputeRays(rig.camera(c), supersample);
}

void Renderer::render(int cam, const SE3& T_w_c, const FrameScene& scene, cv::Mat* radiance,
                      cv::Mat* depth, int row0, int row1) const {
  const CameraRays& R = rays_[cam];
  if (row1 < 0) {
    row0 = 0;
    row1 = R.height;
    radiance->create(R.height, R.width, CV_32F);
    if (depth) depth->create(R.height, R.width, CV_32F);
  }
  const bool spec = scene.specular && scene.specular_gain > 0.0f && !scene.specular->lights.empty();
  RenderCtx ctx{R, world_, {}, {}, scene.texture_contrast, nullptr, scene.specular_gain};
  if (spec) ctx.specular = scene.specular;
  const Eigen::Matrix3f Rwc = T_w_c.rotation().cast<float>();
  for (int r = 0; r < 3; ++r)  // plain floats in the hot loop
    for (int c = 0; c < 3; ++c) ctx.M[3 * r + c] = Rwc(r, c);
  const V3f of = T_w_c.translation().cast<float>();
  for (int a = 0; a < 3; ++a) ctx.o[a] = of[a];
  const float* o = ctx.o;
  auto rotate = [&ctx](const float* b, float* d) { ctx.rotate(b, d); };
  // Every object this frame (static and moving) with its bounding sphere.
  std::vector<const Box*> objects;
  for (const Box& b : world_.boxes) objects.push_back(&b);
  if (scene.dynamic)
    for (const Box& b : *scene.dynamic) objects.push_back(&b);
  std::vector<Sphere> spheres(objects.size());
  for (size_t k = 0; k < objects.size(); ++k) {
    const V3f c = objects[k]->worldCentre();
    spheres[k] = {{c.x(), c.y(), c.z()}, 0.5f * (objects[k]->hi - objects[k]->lo).norm() + 1e-3f};
  }
  std::vector<int> super_cand, tile_cand;
  std::vector<const Box*> cand;
  const int T = CameraRays::kTile, S = CameraRays::kSuper;
  for (int sy = row0 / S; sy * S < row1; ++sy) {
    for (int sx = 0; sx < R.supers_x; ++sx) {
      const float* sc = &R.super_cone[(static_cast<size_t>(sy) * R.supers_x + sx) * 5];
      float axis[3];
      rotate(sc, axis);
      super_cand.clear();
      for (size_t k = 0; k < spheres.size(); ++k)
        if (sphereInCone(spheres[k], o, axis, sc[3], sc[4])) super_cand.push_back(k);
      for (int ty = sy * (S / T); ty < std::min((sy + 1) * (S / T), R.tiles_y); ++ty) {
        const int y0 = std::max(ty * T, row0), y1 = std::min(ty * T + T, row1);
        if (y0 >= y1) continue;
        for (int tx = sx * (S / T); tx < std::min((sx + 1) * (S / T), R.tiles_x); ++tx) {
          const float* tc = &R.tile_cone[(static_cast<size_t>(ty) * R.tiles_x + tx) * 5];
          rotate(tc, axis);
          cand.clear();
          for (int k : super_cand)
            if (sphereInCone(spheres[k], o, axis, tc[3], tc[4])) cand.push_back(objects[k]);
          shadeTile(ctx, tx * T, std::min(tx * T + T, R.width), y0, y1, cand.data(),
                    static_cast<int>(cand.size()), radiance, depth);
        }
      }
    }
  }
}

void Renderer::renderParallel(int cam, const SE3& T_w_c, const FrameScene& scene, cv::Mat* radiance,
                              cv::Mat* depth, int threads) const {
  const CameraRays& R = rays_[cam];
  radiance->create(R.height, R.width, CV_32F);
  if (depth) depth->create(R.height, R.width, CV_32F);
  if (threads <= 1) {
    render(cam, T_w_c, scene, radiance, depth, 0, R.height);
    return;
  }
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k) {
    // Row blocks aligned to super-tiles, so no tile's culling is done twice.
    const int S = CameraRays::kSuper, n_sup = (R.height + S - 1) / S;
    const int r0 = std::min(R.height, S * (n_sup * k / threads));
    const int r1 = std::min(R.height, S * (n_sup * (k + 1) / threads));
    pool.emplace_back([=] { render(cam, T_w_c, scene, radiance, depth, r0, r1); });
  }
  for (auto& t : pool) t.join();
}

bool Renderer::pixelHit(int cam, const SE3& T_w_c, int x, int y, const FrameScene& scene,
                        Vec3* p_w) const {
  const CameraRays& R = rays_[cam];
  const size_t i = static_cast<size_t>(y) * R.width + x;
  if (!R.valid[i]) return false;
  // Double precision along the same ray as the depth image.
  const Vec3 b(R.centres[i * 3], R.centres[i * 3 + 1], R.centres[i * 3 + 2]);
  const Vec3 d = T_w_c.so3() * b;
  const RayHit h =
      world_.intersect(T_w_c.translation().cast<float>(), d.cast<float>(), 1e4f, scene.dynamic);
  if (h.surface < 0) return false;
  *p_w = T_w_c.translation() + static_cast<double>(h.t) * d;
  return true;
}

}  // namespace gvio::sim
