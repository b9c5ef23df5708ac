#pragma once
// Controllable image degradations (`--degrade name[:strength][@t0-t1],...`) and the sensor
// model that turns rendered radiance into 8-bit pixels (gain, lens blobs, shot + read noise).
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/sim/dynamic_bodies.hpp"
#include "gvio/sim/photometric.hpp"
#include "gvio/sim/trajectory.hpp"
#include "gvio/sim/world.hpp"

namespace gvio::sim {

class Renderer;

// One requested degradation; strength in [0, 1]; active on [t0, t1] (seconds from the start,
// 0.3 s linear ramps at the window's edges). No window: the whole sequence, except
// `lowtexture`, which without a window fades textures in 4 s segments every 10 s from t = 5 s.
struct Degradation {
  std::string name;
  double strength = 0.5;
  double t0 = -std::numeric_limits<double>::infinity();
  double t1 = std::numeric_limits<double>::infinity();
  bool has_window = false;
};

// Names: blur, illumination, flicker, exposure, lowlight, dynamic, occlusion, lowtexture,
// vignette, autoexposure, specular, repetitive, textureless, nearobjects (repetitive,
// textureless and nearobjects change the world when it is built; the first two ignore their
// window, nearobjects places its objects at moments inside it).
// Throws std::invalid_argument naming the bad item ("fog", "blur:2", "blur@3").
std::vector<Degradation> parseDegradations(const std::string& list);
std::string toString(const std::vector<Degradation>& list);

struct SensorNoise {
  bool noise_free = false;
  double read_sigma_dn = 1.0;   // read noise (DN) without lowlight
  double shot_dn_per_e = 0.05;  // shot noise variance per DN of signal (DN), without lowlight
};

class DegradationModel {
 public:
  DegradationModel() = default;
  // Draws dynamic bodies along `traj` (they cross in front of the camera) and lens blobs.
  // Adds the moving bodies' textures and the near objects to `world`, makes its surfaces
  // repetitive/textureless, draws lights and glossy faces (call before World::finalize() and
  // building the Renderer).
  DegradationModel(std::vector<Degradation> list, uint64_t seed, const SplineTrajectory& traj,
                   const SE3& T_b_c0, double duration_s, int width, int height,
                   const SensorNoise& noise, World* world);

  // Effective strength of `name` at time t (0 when not requested or outside its window).
  double weight(const std::string& name, double t) const;
  // Motion blur: exposure times (seconds, relative to the frame time) of the sub-renders that
  // are averaged; {0} without blur.
  std::vector<double> exposureOffsets(double t) const;
  float textureContrast(double t) const;
  // Moving bodies at time t (world frame). Empty without `dynamic`.
  std::vector<Box> dynamicBodies(double t) const;
  // Radiance -> 8-bit: gain (illumination, flicker, exposure, lowlight), lens blobs
  // (occlusion), shot and read noise, quantisation. Deterministic in (seed, frame, cam).
  void finishImage(int cam, int frame, double t, const cv::Mat& radiance, cv::Mat* out) const;
  float gain(int cam, int frame, double t) const;  // includes exposure(cam, frame)

  // autoexposure: runs each camera's loop over the frames (sequentially, before rendering),
  // metering a 16-px grid of pixel centres shaded like the renderer (gains, vignetting,
  // highlights, moving bodies, saturation; no blur, lens blobs or noise). Call once the
  // renderer is built; frame_times[k] is frame k's time (s). No-op without autoexposure.
  void runAutoExposure(const Renderer& renderer, const SplineTrajectory& traj,
                       const StereoCalibration& rig, const std::vector<double>& frame_times);
  // The loop's exposure x gain of frame k (1 without autoexposure or outside its window).
  double exposure(int cam, int frame) const;
  // specular: the lights nearest to `camera` (world) for this frame; empty without it.
  SpecularLights specularLights(double t, const Vec3& camera) const;

  const std::vector<Degradation>& list() const { return list_; }
  const std::vector<MovingBody>& movingBodies() const { return bodies_; }
  const std::vector<NearObject>& nearObjects() const { return near_; }

 private:
  std::vector<Degradation> list_;
  uint64_t seed_ = 0;
  SensorNoise noise_;
  std::vector<MovingBody> bodies_;
  std::vector<NearObject> near_;
  cv::Mat blob_alpha_[2];       // CV_32F lens-blob opacity per camera (empty: none)
  std::vector<float> normals_;  // table of standard normals for fast pixel noise
  float baseGain(int cam, int frame, double t) const;  // gain() without the exposure loop
  void buildPhotometric(int width, int height, World* world);
  cv::Mat vignetteFor(int cam, double s) const;
  SpecularLights lights_;
  double vignette_s_ = 0.0;         // strength of the cached maps
  cv::Mat vignette_[2];             // CV_32F, at vignette_s_
  std::vector<float> exposure_[2];  // per frame (empty: 1)
};

}  // namespace gvio::sim
