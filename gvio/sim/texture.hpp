#pragma once
// Procedural surface textures: mip-mapped, power-of-two, 8-bit albedo images in metric
// surface coordinates. Patterns are rich in corners at several scales (value noise, bricks,
// checkers, posters, text-like marks) with honestly plain areas where a surface is plain.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/core.hpp>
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
  float gloss = 0.0f;  // specular coefficient k_s (the `specular` degradation; photometric.hpp)

  // Bilinear lookup with wrap-around at surface coordinates (u, v) in metres; `footprint`
  // is the metric size of the sample (picks the mip level). Returns albedo in [0, 1].
  // Call finalize() after filling `levels` (makeTexture does).
  inline float sample(float u, float v, float footprint) const;
  void finalize();

 private:
  // Flat per-level view for the hot loop (the cv::Mat data stays shared and alive).
  struct Level {
    const uint8_t* data = nullptr;
    size_t step = 0;
    int wmask = 0, hmask = 0;
    float su = 0, sv = 0;  // texels per metre
  };
  Level fast_[24];
  int n_levels_ = 0;
  float inv_texel_ = 100.0f;
};

inline void Texture::finalize() {
  n_levels_ = std::min<int>(static_cast<int>(levels.size()), 24);
  for (int l = 0; l < n_levels_; ++l) {
    const float scale = 1.0f / static_cast<float>(1 << l);
    fast_[l] = {levels[l].ptr<uint8_t>(0), levels[l].step[0], levels[l].cols - 1,
                levels[l].rows - 1,        scale / texel_u,   scale / texel_v};
  }
  inv_texel_ = 1.0f / std::max(texel_u, texel_v);
}

float Texture::sample(float u, float v, float footprint) const {
  int level = 0;
  const float r = footprint * inv_texel_;
  if (r >= 2.0f) {  // floor(log2 r) from the float's exponent bits
    uint32_t bits;
    std::memcpy(&bits, &r, 4);
    level = std::min(static_cast<int>(bits >> 23) - 127, n_levels_ - 1);
  }
  const Level& m = fast_[level];
  const float x = u * m.su - 0.5f, y = v * m.sv - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const int ix = static_cast<int>(fx0), iy = static_cast<int>(fy0);
  const float fx = x - fx0, fy = y - fy0;
  const int x0 = ix & m.wmask, x1 = (ix + 1) & m.wmask;  // power-of-two sizes: wrap by mask
  const uint8_t* r0 = m.data + static_cast<size_t>(iy & m.hmask) * m.step;
  const uint8_t* r1 = m.data + static_cast<size_t>((iy + 1) & m.hmask) * m.step;
  const float a = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float b = r1[x0] + fx * (r1[x1] - r1[x0]);
  return (a + fy * (b - a)) * (1.0f / 255.0f);
}

// A texture covering width_m x height_m (rounded up to a power of two texels at a texel size
// near `texel_m`, at most 2048 per axis). Deterministic in the generator's state.
Texture makeTexture(TextureKind kind, double width_m, double height_m, double texel_m, Rng* rng);

// A texture from a level-0 image (CV_8UC1, power-of-two sides): builds the mip pyramid (each
// level the INTER_AREA half of the previous), the mean and the lookup tables.
Texture textureFromImage(const cv::Mat& level0, double texel_u, double texel_v);

}  // namespace gvio::sim
