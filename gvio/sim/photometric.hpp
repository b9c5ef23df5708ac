#pragma once
// Photometric camera effects of the simulator (docs/simulator.md): vignetting per lens, a real
// camera's auto-exposure control loop per camera, and view-dependent (Phong) specular
// highlights (Phong) from a few lights.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace gvio::sim {

struct World;

// ---- Vignetting: V(r) = (1 + a s r^2)^-2, r = |p - c| / R, R = half the image diagonal,
// c = image centre ((w-1)/2, (h-1)/2) + a per-lens offset. At s = 1 the corners keep 33-37%.
struct VignetteLens {
  double dx = 0.0, dy = 0.0;  // optical centre offset from the image centre (px)
  double a = 0.0;             // falloff at s = 1
};
VignetteLens vignetteLens(int cam);  // cam0: (+6, -4) px, a = 0.75; cam1: (-5, +3) px, a = 0.68
double vignetteFactor(const VignetteLens& lens, double s, int width, int height, double x,
                      double y);
cv::Mat vignetteMap(const VignetteLens& lens, double s, int width, int height);  // CV_32F

// ---- Auto-exposure: an integral controller on the log of the exposure (exposure time x
// analog gain, relative to the nominal 1), quantised in gain steps, with a dead band and an
// update period (its lag). Every `period` frames (from frame `phase`) it meters the mean DN
// M of the frame just taken and, if |e| > dead band with e = 20 log10(target / M) dB, changes
// the exposure by n steps of step_db, n = clamp(round(e / step_db), -max_steps, max_steps)
// (at least one step towards the target), within [min_exposure, max_exposure]; the new
// exposure applies from the next frame.
struct AutoExposureParams {
  double target_dn = 100.0;
  double step_db = 1.0;
  double dead_band_db = 0.75;
  int max_steps = 2;
  int period = 1;
  int phase = 0;
  double min_exposure = 1.0 / 16.0, max_exposure = 16.0;
};
// At strength s for camera `cam`: step 1 + 3 s dB, dead band 0.6 steps, at most 2 steps per
// update, period 1 + round(3 s) frames; target 100 DN (cam0) and 100 (1 + 0.08 s) DN (cam1,
// unit-to-unit difference); cam0's phase is drawn from the seed in [0, period), cam1's is
// half a period later, so the two cameras step at different frames.
AutoExposureParams autoExposureParams(double s, int cam, uint64_t seed);

class AutoExposure {
 public:
  explicit AutoExposure(const AutoExposureParams& p) : p_(p) {}
  double exposure() const { return exposure_; }  // for the next frame
  // Frame `frame` was taken at exposure() and metered `mean_dn`: updates exposure().
  void update(int frame, double mean_dn);
  void reset() { exposure_ = 1.0; }
  const AutoExposureParams& params() const { return p_; }

 private:
  AutoExposureParams p_;
  double exposure_ = 1.0;
};

// The metered mean of a frame: mean over the samples of min(255, exposure * dn_i) (what the
// 8-bit image shows, saturation included; dn_i = 255 x gain x vignetting x radiance; the
// central samples are repeated: centre-weighted metering).
double meteredMean(const std::vector<float>& dn, double exposure);

// ---- Specular highlights (Phong): on a surface with gloss k_s (Texture::gloss), each light j
// adds k_s * s * I * max(0, r.l_j)^32 to the radiance (white, not multiplied by the albedo;
// saturates), r = the view ray mirrored at the surface, l_j the unit direction towards the
// light, only where n.l_j > 0. No distance falloff.
struct SpecularLights {
  std::vector<Eigen::Vector4f> lights;  // xyz and w: 1 a point light at xyz, 0 a direction
  float intensity = 1.5f;               // I
};
constexpr int kMaxFrameLights = 6;  // per frame, the lights nearest the camera
constexpr int kSpecularExponent = 32;

// Radiance added at point p (3 floats) of a face with normal axis `axis` seen along unit ray
// d (3 floats); `gain` = k_s x s. No square root: (r.l)^2 / |l|^2 is cos^2.
inline float specularRadiance(const SpecularLights& L, const float* p, int axis, const float* d,
                              float gain) {
  const float sign = d[axis] > 0.0f ? -1.0f : 1.0f;  // the normal faces the ray
  float r[3] = {d[0], d[1], d[2]};
  r[axis] = -r[axis];  // mirror direction
  float sum = 0.0f;
  for (const Eigen::Vector4f& q : L.lights) {
    float l[3] = {q[0], q[1], q[2]};
    if (q[3] != 0.0f) {
      l[0] -= p[0];
      l[1] -= p[1];
      l[2] -= p[2];
    }
    if (l[axis] * sign <= 0.0f) continue;  // light behind the face
    const float rl = r[0] * l[0] + r[1] * l[1] + r[2] * l[2];
    if (rl <= 0.0f) continue;
    const float ll = l[0] * l[0] + l[1] * l[1] + l[2] * l[2];
    if (rl * rl < 0.65f * ll) continue;  // cos < 0.806: cos^32 < 1e-3
    float c2 = rl * rl / ll;
    for (int k = 0; k < 4; ++k) c2 *= c2;  // (cos^2)^16
    sum += c2;
  }
  return gain * L.intensity * sum;
}

// Lights and glossy surfaces of a world, deterministic in the seed: room: 4 point lights
// 0.3 m under the ceiling (uniform over the room's inner 80%); street: lamps every 12 m on
// both sides, 2.5 m in from the street's edge, 5 m high. Gloss: the floor / ground k_s = 0.8;
// every other static face with probability 0.5 k_s ~ U(0.3, 1), else 0.
SpecularLights makeSpecularLights(World* world, uint64_t seed);
// The (at most kMaxFrameLights) lights nearest to `camera` (directional lights first).
SpecularLights nearestLights(const SpecularLights& all, const Eigen::Vector3f& camera);

}  // namespace gvio::sim
