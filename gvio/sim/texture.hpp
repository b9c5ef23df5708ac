#pragma once
// Procedural surface textures: mip-mapped, power-of-two, 8-bit albedo images in metric
// surface coordinates. Patterns are rich in corners at several scales (value noise, bricks,
// checkers, posters, text-like marks) with honestly plain areas where a surface is plain.
#include <opencv2/core.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace gvio::sim {

class Rng;

enum class TextureKind {
  kNoise,    // multi-octave value noise (concrete, plaster)
  kBricks,   // running-bond bricks with mortar
  kChecker,  // calibration-like checkers with jitter
  kPosters,  // a mostly plain wall with posters and signs (low texture between them)
  kText,     // rows of text-like glyphs on a light background
  kPlain,    // nearly uniform: a faint gradient and sensor-level grain only
  kFacade,   // building front: window grid, frames, bricks
  kTiles,    // indoor floor: tiles with grout lines, fine grain, scuffs
  kAsphalt,  // road: fine grain, patches, dashed lane markings along u
};
TextureKind parseTextureKind(const std::string& name);

// Mip pyramid: levels[0] is the full resolution (width and height powers of two); each level
// halves both. texel_u/v: metres per texel at level 0 along the surface axes.
struct Texture {
  std::vector<cv::Mat> levels;  // CV_8UC1
  float texel_u = 0.01f;
  float texel_v = 0.01f;
  float mean = 0.5f;  // mean albedo in [0, 1] (the lowtexture degradation fades towards it)

  // Bilinear lookup with wrap-around at surface coordinates (u, v) in metres; `footprint`
  // is the metric size of the sample (picks the mip level). Returns albedo in [0, 1].
  inline float sample(float u, float v, float footprint) const;
};

float Texture::sample(float u, float v, float footprint) const {
  int level = 0;
  const float r = footprint / std::max(texel_u, texel_v);
  if (r >= 2.0f) level = std::min(std::ilogb(r), static_cast<int>(levels.size()) - 1);
  const cv::Mat& m = levels[level];
  const float scale = 1.0f / static_cast<float>(1 << level);
  const float x = u * scale / texel_u - 0.5f, y = v * scale / texel_v - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const int ix = static_cast<int>(fx0), iy = static_cast<int>(fy0);
  const float fx = x - fx0, fy = y - fy0;
  const int wm = m.cols - 1, hm = m.rows - 1;  // power-of-two sizes: wrap with a mask
  const int x0 = ix & wm, x1 = (ix + 1) & wm;
  const uint8_t* r0 = m.ptr<uint8_t>(iy & hm);
  const uint8_t* r1 = m.ptr<uint8_t>((iy + 1) & hm);
  const float a = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float b = r1[x0] + fx * (r1[x1] - r1[x0]);
  return (a + fy * (b - a)) * (1.0f / 255.0f);
}

// A texture covering width_m x height_m (rounded up to a power of two texels at a texel size
// near `texel_m`, at most 2048 per axis). Deterministic in the generator's state.
Texture makeTexture(TextureKind kind, double width_m, double height_m, double texel_m, Rng* rng);

}  // namespace gvio::sim
