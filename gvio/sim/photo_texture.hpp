#pragma once
// Surface content chosen when the world is built (docs/simulator.md): photographs mapped onto
// the surfaces (`--textures DIR`), strictly periodic textures (`repetitive`: stereo aliasing)
// and textureless large faces (`textureless`).
#include <cstdint>
#include <string>
#include <vector>

#include "gvio/sim/texture.hpp"

namespace gvio::sim {

struct World;

// One face of the static world: its texture slot and metric size (the ground: infinite).
struct FaceRef {
  int* texture;
  double width_m, height_m;
  bool is_floor;  // the room's floor or the street's ground
};
// The room's six faces, the ground, then every face of every box, in that order.
std::vector<FaceRef> staticFaces(World* world);

// Photo textures: one tile of a photo is kPhotoTileM metres wide (its aspect kept).
constexpr double kPhotoTileM = 2.0;
// Sorted *.png / *.jpg / *.jpeg files of `dir`. Throws std::runtime_error naming the folder
// when it cannot be read or holds no such file.
std::vector<std::string> listPhotos(const std::string& dir);
// A photo as a texture: gray, resized (INTER_AREA) to W x H, the powers of two nearest (in
// log2) to its width and height, each within [64, 1024]; texel_u = kPhotoTileM / W,
// texel_v = kPhotoTileM (h / w) / H; tiled (wrap-around) and mip-mapped. Throws naming the
// file when it cannot be decoded.
Texture photoTexture(const std::string& path);
// Every static face gets the photo listPhotos(dir)[i], i drawn per face from the seed (each
// photo decoded once). Moving bodies keep their procedural textures.
void applyPhotoTextures(World* world, const std::string& dir, uint64_t seed);

// `textureless`: every large face (area >= 10 m^2, and the ground) faded towards its mean:
// texel = mean + (1 - s) (texel - mean) on every mip level (s = 1: uniform).
constexpr double kTexturelessMinArea = 10.0;
void makeTextureless(World* world, double s);

// `repetitive`: a strictly periodic texture: one random tile of p x p texels (p = 8, 16 or
// 32; texel 1 cm: periods 8, 16, 32 cm), blocks on a background, repeated over the face (the
// power-of-two size is a multiple of p, so the wrap-around is seamless too).
constexpr double kRepetitiveTexelM = 0.01;
Texture periodicTexture(int period_texels, double width_m, double height_m, Rng* rng);
// With probability s each static face gets a periodic texture (period drawn per face).
void makeRepetitive(World* world, double s, uint64_t seed);

}  // namespace gvio::sim
