#include "gvio/sim/degradations.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "gvio/sim/photo_texture.hpp"
#include "gvio/sim/rng.hpp"

namespace gvio::sim {
namespace {

const char* const kNames[] = {"blur",     "illumination", "flicker",   "exposure",
                              "lowlight", "dynamic",      "occlusion", "lowtexture",
                              // photometric.hpp, photo_texture.hpp
                              "vignette", "autoexposure", "specular",  "repetitive",
                              "textureless",
                              // dynamic_bodies.hpp
                              "nearobjects"};

bool parseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*out);
}

double ramp(double t, double t0, double t1) {
  const double r = 0.3;
  if (t < t0 - r || t > t1 + r) return 0.0;
  if (t < t0) return (t - (t0 - r)) / r;
  if (t > t1) return ((t1 + r) - t) / r;
  return 1.0;
}

}  // namespace

std::vector<Degradation> parseDegradations(const std::string& list) {
  std::vector<Degradation> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    Degradation d;
    std::string spec = item, window;
    if (const size_t at = spec.find('@'); at != std::string::npos) {
      window = spec.substr(at + 1);
      spec = spec.substr(0, at);
      const size_t dash = window.find('-', 1);
      if (dash == std::string::npos || !parseDouble(window.substr(0, dash), &d.t0) ||
          !parseDouble(window.substr(dash + 1), &d.t1) || d.t1 < d.t0) {
        throw std::invalid_argument("--degrade '" + item + "': window must be @t0-t1 (seconds)");
      }
      d.has_window = true;
    }
    d.name = spec.substr(0, spec.find(':'));
    if (std::find(std::begin(kNames), std::end(kNames), d.name) == std::end(kNames)) {
      throw std::invalid_argument("--degrade '" + item + "': unknown name '" + d.name +
                                  "' (blur, illumination, flicker, exposure, lowlight, dynamic, "
                                  "occlusion, lowtexture, vignette, autoexposure, specular, "
                                  "repetitive, textureless, nearobjects)");
    }
    if (const size_t colon = spec.find(':'); colon != std::string::npos) {
      if (!parseDouble(spec.substr(colon + 1), &d.strength) || d.strength < 0.0 ||
          d.strength > 1.0) {
        throw std::invalid_argument("--degrade '" + item + "': strength must be in [0, 1]");
      }
    }
    out.push_back(d);
  }
  return out;
}

std::string toString(const std::vector<Degradation>& list) {
  std::ostringstream o;
  for (size_t i = 0; i < list.size(); ++i) {
    o << (i ? "," : "") << list[i].name << ":" << list[i].strength;
    if (list[i].has_window) o << "@" << list[i].t0 << "-" << list[i].t1;
  }
  return list.empty() ? "none" : o.str();
}

DegradationModel::DegradationModel(std::vector<Degradation> list, uint64_t seed,
                                   const SplineTrajectory& traj, const SE3& T_b_c0,
                                   double duration_s, int width, int height,
                                   const SensorNoise& noise, World* world)
    : list_(std::move(list)), seed_(seed), noise_(noise) {
  Rng rng = Rng::derive(seed, 0x64656772ULL);
  normals_.resize(1 << 20);
  for (float& v : normals_) v = static_cast<float>(rng.normal());
  // Moving bodies: each crosses the optical axis 2-5 m ahead at its time, moving sideways.
  double s_dyn = 0.0;
  for (const auto& d : list_) {
    if (d.name == "dynamic") s_dyn = std::max(s_dyn, d.strength);
  }
  bodies_ = makeMovingBodies(s_dyn, seed, traj, T_b_c0, duration_s, world);
  for (const auto& d : list_) {  // objects the path passes at 0.3-1 m
    if (d.name != "nearobjects") continue;
    const auto objs = addNearObjects(d.strength, d.t0, d.t1, seed + near_.size(), traj, T_b_c0,
                                     duration_s, world);
    near_.insert(near_.end(), objs.begin(), objs.end());
  }
  // Lens blobs (dirt, raindrops): soft discs of opacity, different on each lens.
  for (const auto& d : list_) {
    if (d.name != "occlusion") continue;
    for (int c = 0; c < 2; ++c) {
      cv::Mat a(height, width, CV_32F, cv::Scalar(0));
      const int n = 2 + static_cast<int>(std::lround(8 * d.strength));
      for (int i = 0; i < n; ++i) {
        const cv::Point p(rng.uniformInt(0, width - 1), rng.uniformInt(0, height - 1));
        const int r = static_cast<int>(rng.uniform(15, 30 + 50 * d.strength));
        cv::circle(a, p, r, cv::Scalar(rng.uniform(0.5, 0.6 + 0.35 * d.strength)), cv::FILLED);
      }
      cv::GaussianBlur(a, a, cv::Size(0, 0), 6.0);
      blob_alpha_[c] = cv::min(a, 0.95);
    }
  }
  buildPhotometric(width, height, world);
}

void DegradationModel::buildPhotometric(int width, int height, World* world) {
  double s_rep = 0.0, s_flat = 0.0, s_spec = 0.0;
  for (const auto& d : list_) {
    if (d.name == "repetitive") s_rep = std::max(s_rep, d.strength);
    if (d.name == "textureless") s_flat = std::max(s_flat, d.strength);
    if (d.name == "specular") s_spec = std::max(s_spec, d.strength);
    if (d.name == "vignette") vignette_s_ = std::max(vignette_s_, d.strength);
  }
  if (world && s_rep > 0.0) makeRepetitive(world, s_rep, seed_);
  if (world && s_flat > 0.0) makeTextureless(world, s_flat);
  if (world && s_spec > 0.0) lights_ = makeSpecularLights(world, seed_);
  for (int c = 0; c < 2 && vignette_s_ > 0.0; ++c)
    vignette_[c] = vignetteMap(vignetteLens(c), vignette_s_, width, height);
}

cv::Mat DegradationModel::vignetteFor(int cam, double s) const {
  if (s == vignette_s_ && !vignette_[cam].empty()) return vignette_[cam];
  const cv::Size size = vignette_[cam].empty() ? cv::Size(0, 0) : vignette_[cam].size();
  return vignetteMap(vignetteLens(cam), s, size.width, size.height);
}

double DegradationModel::exposure(int cam, int frame) const {
  const std::vector<float>& e = exposure_[cam];
  return frame >= 0 && frame < static_cast<int>(e.size()) ? e[frame] : 1.0;
}

SpecularLights DegradationModel::specularLights(double t, const Vec3& camera) const {
  if (lights_.lights.empty() || weight("specular", t) <= 0.0) return {};
  return nearestLights(lights_, camera.cast<float>());
}

double DegradationModel::weight(const std::string& name, double t) const {
  double w = 0.0;
  for (const auto& d : list_) {
    if (d.name != name) continue;
    double env = 1.0;
    if (d.has_window) {
      env = ramp(t, d.t0, d.t1);
    } else if (name == "lowtexture") {
      const double phase = std::fmod(t - 5.0 + 10.0, 10.0);
      env = t < 4.7 ? 0.0 : ramp(phase, 0.3, 3.7);
    }
    w = std::max(w, d.strength * env);
  }
  return w;
}

std::vector<double> DegradationModel::exposureOffsets(double t) const {
  const double s = weight("blur", t);
  if (s <= 0.0) return {0.0};
  // Exposure up to 20 ms, sampled by K sub-renders (box filter over the exposure).
  const double exposure = 0.02 * s;
  const int k = 2 + static_cast<int>(std::ceil(6 * s));
  std::vector<double> off(k);
  for (int i = 0; i < k; ++i) off[i] = exposure * ((i + 0.5) / k - 0.5);
  return off;
}

float DegradationModel::textureContrast(double t) const {
  return static_cast<float>(1.0 - weight("lowtexture", t));
}

std::vector<Box> DegradationModel::dynamicBodies(double t) const {
  std::vector<Box> out;
  for (const MovingBody& b : bodies_) {
    if (std::abs(t - b.t_cross) > b.window()) continue;  // far away, not worth testing
    out.push_back(b.boxAt(t));
  }
  return out;
}

float DegradationModel::gain(int cam, int frame, double t) const {
  return static_cast<float>(baseGain(cam, frame, t) * exposure(cam, frame));
}

float DegradationModel::baseGain(int cam, int frame, double t) const {
  double g = 1.0;
  if (const double s = weight("illumination", t); s > 0)
    g *= 1.0 + 0.6 * s * std::sin(2 * M_PI * t / 8.0) * std::cos(2 * M_PI * t / 23.0);
  if (const double s = weight("flicker", t); s > 0) {
    Rng r = Rng::derive(seed_, 0x666c6963ULL, frame);
    g *= 1.0 + 0.35 * s * r.uniform(-1.0, 1.0);
  }
  if (const double s = weight("exposure", t); s > 0 && cam == 1) g *= 1.0 + 0.6 * s;
  if (const double s = weight("lowlight", t); s > 0) g *= 1.0 - 0.8 * s;
  return static_cast<float>(g);
}

void DegradationModel::finishImage(int cam, int frame, double t, const cv::Mat& radiance,
                                   cv::Mat* out) const {
  const float g = 255.0f * gain(cam, frame, t);
  cv::Mat img;
  radiance.convertTo(img, CV_32F, g);
  const double s_occ = weight("occlusion", t);
  if (s_occ > 0 && !blob_alpha_[cam].empty()) {
    // A blob shows a defocused, darkened view: (1 - a) I + a (0.5 blur(I) + 20).
    cv::Mat blurred;
    cv::blur(img, blurred, cv::Size(41, 41));
    blurred = 0.5 * blurred + 20.0;
    cv::Mat a = blob_alpha_[cam];
    img = img.mul(1.0 - a) + blurred.mul(a);
  }
  if (const double s_vig = weight("vignette", t); s_vig > 0) img = img.mul(vignetteFor(cam, s_vig));
  const double s_low = weight("lowlight", t);
  // The exposure loop's gain above 1 is analog gain: it amplifies read and shot noise.
  const double amp = std::max(1.0, exposure(cam, frame));
  const float read = static_cast<float>(amp * (noise_.read_sigma_dn + 4.0 * s_low));
  const float shot = static_cast<float>(amp * (noise_.shot_dn_per_e + 1.5 * s_low));
  const float offset = cam == 1 ? static_cast<float>(12.0 * weight("exposure", t)) : 0.0f;
  out->create(img.size(), CV_8U);
  Rng r = Rng::derive(seed_, 0x6e6f6973ULL + cam, frame);
  const uint32_t mask = static_cast<uint32_t>(normals_.size() - 1);
  uint32_t idx = static_cast<uint32_t>(r.next());
  const uint32_t stride = static_cast<uint32_t>(r.next()) | 1u;  // odd: visits the whole table
  for (int y = 0; y < img.rows; ++y) {
    const float* p = img.ptr<float>(y);
    uint8_t* o = out->ptr<uint8_t>(y);
    for (int x = 0; x < img.cols; ++x) {
      float v = p[x] + offset;
      if (!noise_.noise_free) {
        const float sigma = std::sqrt(read * read + shot * std::max(v, 0.0f));
        v += sigma * normals_[idx & mask];
        idx += stride;
      }
      o[x] = static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
}

}  // namespace gvio::sim
