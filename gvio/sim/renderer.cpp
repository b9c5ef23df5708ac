#include "gvio/sim/renderer.hpp"

#include <thread>

namespace gvio::sim {
namespace {

using V3f = Eigen::Vector3f;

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
  const Eigen::Matrix3f Rwc = T_w_c.rotation().cast<float>();
  const V3f o = T_w_c.translation().cast<float>();
  const int ss = R.supersample * R.supersample;
  const float inv_ss = 1.0f / ss, inv_s = 1.0f / R.supersample;
  const float contrast = scene.texture_contrast;
  const std::vector<Texture>& tex = world_.textures;
  for (int y = row0; y < row1; ++y) {
    float* out = radiance->ptr<float>(y);
    float* dout = depth ? depth->ptr<float>(y) : nullptr;
    for (int x = 0; x < R.width; ++x) {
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
        const V3f d = Rwc * V3f(b[0], b[1], b[2]);
        const RayHit h = world_.intersect(o, d, 1e4f, scene.dynamic);
        if (h.surface < 0) {
          acc += world_.sky_brightness * (0.92f + 0.08f * d.z());
          continue;
        }
        const Texture& t = tex[h.surface];
        const float foot = h.t * ang / std::max(h.cos_incidence, 0.1f);
        float a = t.sample(h.u, h.v, foot);
        if (contrast != 1.0f) a = t.mean + contrast * (a - t.mean);
        acc += a * h.shade;
      }
      out[x] = acc * inv_ss;
      if (dout) {
        const float* c = &R.centres[i * 3];
        const V3f d = Rwc * V3f(c[0], c[1], c[2]);
        const RayHit h = world_.intersect(o, d, 1e4f, scene.dynamic);
        dout[x] = h.surface < 0 ? 0.0f : h.t * c[2];
      }
    }
  }
}

void Renderer::renderParallel(int cam, const SE3& T_w_c, const FrameScene& scene,
                              cv::Mat* radiance, cv::Mat* depth, int threads) const {
  const CameraRays& R = rays_[cam];
  radiance->create(R.height, R.width, CV_32F);
  if (depth) depth->create(R.height, R.width, CV_32F);
  if (threads <= 1) {
    render(cam, T_w_c, scene, radiance, depth, 0, R.height);
    return;
  }
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k) {
    const int r0 = R.height * k / threads, r1 = R.height * (k + 1) / threads;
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
  const RayHit h = world_.intersect(T_w_c.translation().cast<float>(), d.cast<float>(), 1e4f,
                                    scene.dynamic);
  if (h.surface < 0) return false;
  *p_w = T_w_c.translation() + static_cast<double>(h.t) * d;
  return true;
}

}  // namespace gvio::sim
