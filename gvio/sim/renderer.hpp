#pragma once
// Ray-casting renderer: for each camera the bearing of every sub-pixel sample is unprojected
// through the real lens model (radtan distortion) once; a frame is then one ray-world
// intersection and one mip-mapped texture lookup per sample, averaged over s x s samples per
// pixel (anti-aliasing). Output is linear radiance (albedo x shade) and, on request, the true
// depth (z in the camera frame) of each pixel centre.
#include <opencv2/core.hpp>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/sim/photometric.hpp"
#include "gvio/sim/world.hpp"

namespace gvio::sim {

struct CameraRays {
  int width = 0, height = 0, supersample = 1;
  // Unit bearings, camera frame: sample j (row-major s x s inside the pixel) of pixel (x, y)
  // at index ((y * width + x) * s * s + j) * 3.
  std::vector<float> samples;
  std::vector<float> centres;      // bearing of each pixel centre, (y * width + x) * 3
  std::vector<float> pixel_angle;  // angular size of one pixel at its centre (rad)
  std::vector<uint8_t> valid;      // 0 where the lens model cannot unproject the pixel
  // Cones bounding the sample rays of each tile (kTile x kTile pixels) and super-tile
  // (kSuper x kSuper): axis (3 floats), cos and sin of the half-angle. The renderer tests the
  // objects' bounding spheres against them once per frame, so each ray only meets the few
  // boxes that can lie in its tile (the "tile culling" of real-time ray casters).
  static constexpr int kTile = 8, kSuper = 32;
  int tiles_x = 0, tiles_y = 0, supers_x = 0, supers_y = 0;
  std::vector<float> tile_cone, super_cone;  // 5 floats per (super-)tile
};
// Sub-sample j sits at pixel offset ((j % s) + 0.5) / s - 0.5 (and likewise in y), pixel
// centres at integer coordinates (the CameraModel convention).
CameraRays precomputeRays(const CameraModel& cam, int supersample);

// What changes per frame besides the pose.
struct FrameScene {
  const std::vector<Box>* dynamic = nullptr;  // moving bodies at this instant (world frame)
  float texture_contrast = 1.0f;              // 1: full texture; 0: every surface its mean
  const SpecularLights* specular = nullptr;   // highlights on glossy faces (photometric.hpp)
  float specular_gain = 0.0f;                 // the `specular` strength s
};

class Renderer {
 public:
  Renderer(const World& world, const StereoCalibration& rig, int supersample = 2);

  // Renders camera `cam` at pose T_w_c: radiance (CV_32F, [0, 1]) and optionally depth (CV_32F,
  // z of the hit in the camera frame, 0 where the ray hits nothing). Only rows [row0, row1)
  // are written (the images must then be allocated by the caller); row1 < 0: all rows.
  void render(int cam, const SE3& T_w_c, const FrameScene& scene, cv::Mat* radiance, cv::Mat* depth,
              int row0 = 0, int row1 = -1) const;
  // Same, splitting rows over `threads` std::threads.
  void renderParallel(int cam, const SE3& T_w_c, const FrameScene& scene, cv::Mat* radiance,
                      cv::Mat* depth, int threads) const;

  // The world point seen at the centre of pixel (x, y) (false if the ray hits nothing).
  bool pixelHit(int cam, const SE3& T_w_c, int x, int y, const FrameScene& scene, Vec3* p_w) const;

  const CameraRays& rays(int cam) const { return rays_[cam]; }
  const World& world() const { return world_; }

 private:
  const World& world_;
  CameraRays rays_[2];
};

}  // namespace gvio::sim
