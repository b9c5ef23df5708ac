#include "gvio/sim/photometric.hpp"

#include <algorithm>
#include <cmath>

#include "gvio/sim/degradations.hpp"
#include "gvio/sim/photo_texture.hpp"
#include "gvio/sim/renderer.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/world.hpp"

namespace gvio::sim {

VignetteLens vignetteLens(int cam) {
  return cam == 0 ? VignetteLens{6.0, -4.0, 0.75} : VignetteLens{-5.0, 3.0, 0.68};
}

double vignetteFactor(const VignetteLens& lens, double s, int width, int height, double x,
                      double y) {
  const double cx = 0.5 * (width - 1) + lens.dx, cy = 0.5 * (height - 1) + lens.dy;
  const double r2 =
      ((x - cx) * (x - cx) + (y - cy) * (y - cy)) /
      (0.25 * (static_cast<double>(width) * width + static_cast<double>(height) * height));
  const double q = 1.0 + lens.a * s * r2;
  return 1.0 / (q * q);
}

cv::Mat vignetteMap(const VignetteLens& lens, double s, int width, int height) {
  cv::Mat m(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    float* row = m.ptr<float>(y);
    for (int x = 0; x < width; ++x)
      row[x] = static_cast<float>(vignetteFactor(lens, s, width, height, x, y));
  }
  return m;
}

AutoExposureParams autoExposureParams(double s, int cam, uint64_t seed) {
  AutoExposureParams p;
  p.step_db = 1.0 + 3.0 * s;
  p.dead_band_db = 0.6 * p.step_db;
  p.max_steps = 2;
  p.period = 1 + static_cast<int>(std::lround(3.0 * s));
  p.target_dn = 100.0 * (cam == 1 ? 1.0 + 0.08 * s : 1.0);
  Rng rng = Rng::derive(seed, 0x61657870ULL);
  const int phase0 = rng.uniformInt(0, p.period - 1);
  p.phase = cam == 0 ? phase0 : (phase0 + p.period / 2) % p.period;
  return p;
}

void AutoExposure::update(int frame, double mean_dn) {
  if (frame < p_.phase || (frame - p_.phase) % p_.period != 0) return;
  const double e = 20.0 * std::log10(p_.target_dn / std::max(mean_dn, 0.5));
  if (std::abs(e) <= p_.dead_band_db) return;
  int n = static_cast<int>(std::lround(e / p_.step_db));
  n = std::clamp(n, -p_.max_steps, p_.max_steps);
  if (n == 0) n = e > 0 ? 1 : -1;
  exposure_ = std::clamp(exposure_ * std::pow(10.0, n * p_.step_db / 20.0), p_.min_exposure,
                         p_.max_exposure);
}

double meteredMean(const std::vector<float>& dn, double exposure) {
  if (dn.empty()) return 0.0;
  double sum = 0.0;
  for (float v : dn) sum += std::min(255.0, exposure * v);
  return sum / static_cast<double>(dn.size());
}

SpecularLights makeSpecularLights(World* w, uint64_t seed) {
  Rng rng = Rng::derive(seed, 0x73706563ULL);
  SpecularLights L;
  if (w->has_room) {
    const Eigen::Vector3f lo = w->room.lo, hi = w->room.hi;
    for (int i = 0; i < 4; ++i) {
      const float x = lo.x() + (hi.x() - lo.x()) * static_cast<float>(rng.uniform(0.1, 0.9));
      const float y = lo.y() + (hi.y() - lo.y()) * static_cast<float>(rng.uniform(0.1, 0.9));
      L.lights.emplace_back(x, y, hi.z() - 0.3f, 1.0f);
    }
  } else {
    const Aabb& f = w->flight_box;
    const double y = std::max(std::abs(f.lo.y()), std::abs(f.hi.y())) + 1.0;
    for (double x = w->extent.lo.x(); x <= w->extent.hi.x(); x += 12.0)
      for (double side : {-1.0, 1.0})
        L.lights.emplace_back(static_cast<float>(x), static_cast<float>(side * y),
                              static_cast<float>(w->ground_z + 5.0), 1.0f);
  }
  for (const FaceRef& f : staticFaces(w)) {
    Texture& t = w->textures[*f.texture];
    if (f.is_floor) {
      t.gloss = 0.8f;
    } else if (rng.uniform() < 0.5) {
      t.gloss = static_cast<float>(rng.uniform(0.3, 1.0));
    } else {
      t.gloss = 0.0f;
      rng.uniform();  // same draws either way
    }
  }
  return L;
}

SpecularLights nearestLights(const SpecularLights& all, const Eigen::Vector3f& camera) {
  SpecularLights out;
  out.intensity = all.intensity;
  std::vector<std::pair<float, int>> by_distance;
  for (size_t i = 0; i < all.lights.size(); ++i) {
    const Eigen::Vector4f& q = all.lights[i];
    const float d = q[3] == 0.0f ? -1.0f : (q.head<3>() - camera).squaredNorm();
    by_distance.emplace_back(d, static_cast<int>(i));
  }
  const size_t n = std::min<size_t>(by_distance.size(), kMaxFrameLights);
  std::partial_sort(by_distance.begin(), by_distance.begin() + n, by_distance.end());
  for (size_t i = 0; i < n; ++i) out.lights.push_back(all.lights[by_distance[i].second]);
  return out;
}

namespace {

// Radiance at the centres of the pixels (x, y) = (step/2 + i step, step/2 + j step), shaded
// as the renderer shades them, with the footprint of a whole metering cell (so the mip level
// averages over the cell); times the per-pixel factor `dn_scale` (gain x vignetting x 255).
// Centre-weighted: a sample in the central half of the image (in x and in y) is stored 3 times.
void meterFrame(const Renderer& r, int cam, const SE3& T_w_c, const FrameScene& scene, int step,
                const cv::Mat& dn_scale, std::vector<float>* dn) {
  const CameraRays& R = r.rays(cam);
  const World& w = r.world();
  const Eigen::Matrix3f Rwc = T_w_c.rotation().cast<float>();
  const Eigen::Vector3f o = T_w_c.translation().cast<float>();
  dn->clear();
  for (int y = step / 2; y < R.height; y += step) {
    for (int x = step / 2; x < R.width; x += step) {
      const size_t i = static_cast<size_t>(y) * R.width + x;
      if (!R.valid[i]) continue;
      const Eigen::Vector3f d =
          Rwc * Eigen::Vector3f(R.centres[i * 3], R.centres[i * 3 + 1], R.centres[i * 3 + 2]);
      const RayHit h = w.intersect(o, d, 1e4f, scene.dynamic);
      float rad;
      if (h.surface < 0) {
        rad = w.sky_brightness * (0.92f + 0.08f * d.z());
      } else {
        const Texture& t = w.textures[h.surface];
        const float foot = h.t * R.pixel_angle[i] * step / std::max(h.cos_incidence, 0.1f);
        float a = t.sample(h.u, h.v, foot);
        a = t.mean + scene.texture_contrast * (a - t.mean);
        rad = a * h.shade;
        if (scene.specular && scene.specular_gain > 0.0f && t.gloss > 0.0f) {
          const Eigen::Vector3f p = o + h.t * d;
          rad += specularRadiance(*scene.specular, p.data(), h.axis, d.data(),
                                  scene.specular_gain * t.gloss);
        }
      }
      const bool centre = 4 * x >= R.width && 4 * x < 3 * R.width && 4 * y >= R.height &&
                          4 * y < 3 * R.height;
      dn->insert(dn->end(), centre ? 3 : 1, rad * dn_scale.at<float>(y, x));
    }
  }
}

}  // namespace

void DegradationModel::runAutoExposure(const Renderer& renderer, const SplineTrajectory& traj,
                                       const StereoCalibration& rig,
                                       const std::vector<double>& frame_times) {
  double s = 0.0;
  for (const Degradation& d : list_)
    if (d.name == "autoexposure") s = std::max(s, d.strength);
  if (s <= 0.0) return;
  const int step = 16;
  std::vector<float> dn;
  for (int c = 0; c < 2; ++c) {
    AutoExposure ae(autoExposureParams(s, c, seed_));
    exposure_[c].assign(frame_times.size(), 1.0f);
    const int w = renderer.rays(c).width, h = renderer.rays(c).height;
    for (size_t k = 0; k < frame_times.size(); ++k) {
      const double t = frame_times[k];
      if (weight("autoexposure", t) <= 0.0) {  // loop off: nominal exposure
        ae.reset();
        continue;
      }
      exposure_[c][k] = static_cast<float>(ae.exposure());
      const SE3 T_w_c = traj.pose(t) * rig.T_b_c(c);
      const std::vector<Box> bodies = dynamicBodies(t);
      const SpecularLights lights = specularLights(t, traj.pose(t).translation());
      FrameScene scene;
      scene.dynamic = &bodies;
      scene.texture_contrast = textureContrast(t);
      scene.specular = lights.lights.empty() ? nullptr : &lights;
      scene.specular_gain = static_cast<float>(weight("specular", t));
      const double v = weight("vignette", t);
      const cv::Mat vig = v > 0.0 ? vignetteFor(c, v) : cv::Mat(h, w, CV_32F, cv::Scalar(1.0f));
      meterFrame(renderer, c, T_w_c, scene, step,
                 vig * (255.0 * baseGain(c, static_cast<int>(k), t)), &dn);
      ae.update(static_cast<int>(k), meteredMean(dn, exposure_[c][k]));
    }
  }
}

}  // namespace gvio::sim
