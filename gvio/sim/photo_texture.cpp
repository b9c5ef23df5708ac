#include "gvio/sim/photo_texture.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "gvio/io/image_io.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/world.hpp"

namespace gvio::sim {
namespace fs = std::filesystem;
namespace {

// Extents (w, h) of face f of a box with size s, in texture coordinates (world.hpp's rule).
std::pair<double, double> faceExtent(const Eigen::Vector3f& size, int f) {
  const int a = f / 2;
  if (a == 0) return {size.y(), size.z()};
  if (a == 1) return {size.x(), size.z()};
  return {size.x(), size.y()};
}

int nearestPow2(int n) {
  const int e = static_cast<int>(std::lround(std::log2(std::max(n, 1))));
  return 1 << std::clamp(e, 6, 10);
}

int pow2Cover(double extent_m, double texel_m, int period) {
  int n = std::max(16, period);
  while (n < 2048 && n * texel_m < extent_m) n *= 2;
  return n;
}

}  // namespace

std::vector<FaceRef> staticFaces(World* w) {
  std::vector<FaceRef> out;
  const double inf = std::numeric_limits<double>::infinity();
  if (w->has_room) {
    const Eigen::Vector3f s = w->room.hi - w->room.lo;
    for (int f = 0; f < 6; ++f) {
      const auto [fw, fh] = faceExtent(s, f);
      out.push_back({&w->room.texture[f], fw, fh, f == 4});
    }
  }
  if (w->has_ground) out.push_back({&w->ground_texture, inf, inf, true});
  for (Box& b : w->boxes) {
    const Eigen::Vector3f s = b.hi - b.lo;
    for (int f = 0; f < 6; ++f) {
      const auto [fw, fh] = faceExtent(s, f);
      out.push_back({&b.texture[f], fw, fh, false});
    }
  }
  return out;
}

std::vector<std::string> listPhotos(const std::string& dir) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot read the folder (--textures): " + ec.message());
  std::vector<std::string> out;
  for (const auto& e : it) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg"))
      out.push_back(e.path().string());
  }
  if (out.empty()) throw std::runtime_error(dir + ": no PNG or JPEG images (--textures)");
  std::sort(out.begin(), out.end());
  return out;
}

Texture photoTexture(const std::string& path) {
  if (!imageFileSupported(path))
    throw std::runtime_error(path + ": not a " + std::string(supportedImageFormats()) +
                             " image (--textures)");
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error(path + ": cannot decode the image (--textures)");
  cv::Mat level;
  cv::resize(img, level, cv::Size(nearestPow2(img.cols), nearestPow2(img.rows)), 0, 0,
             cv::INTER_AREA);
  const double tu = kPhotoTileM / level.cols;
  const double tv = kPhotoTileM * img.rows / img.cols / level.rows;
  return textureFromImage(level, tu, tv);
}

void applyPhotoTextures(World* w, const std::string& dir, uint64_t seed) {
  const std::vector<std::string> photos = listPhotos(dir);
  Rng rng = Rng::derive(seed, 0x70686f74ULL);
  std::map<int, int> loaded;  // photo index -> texture index
  for (const FaceRef& f : staticFaces(w)) {
    const int i = rng.uniformInt(0, static_cast<int>(photos.size()) - 1);
    auto it = loaded.find(i);
    if (it == loaded.end()) {
      w->textures.push_back(photoTexture(photos[i]));
      it = loaded.emplace(i, static_cast<int>(w->textures.size()) - 1).first;
    }
    *f.texture = it->second;
  }
}

void makeTextureless(World* w, double s) {
  if (s <= 0.0) return;
  for (const FaceRef& f : staticFaces(w)) {
    if (!(f.width_m * f.height_m >= kTexturelessMinArea)) continue;
    Texture t = w->textures[*f.texture];  // a faded copy: textures may be shared (photos)
    const double m = 255.0 * t.mean;
    for (cv::Mat& level : t.levels) {
      cv::Mat faded;
      level.convertTo(faded, CV_8U, 1.0 - s, s * m);  // mean + (1 - s)(x - mean)
      level = faded;
    }
    t.finalize();
    w->textures.push_back(t);
    *f.texture = static_cast<int>(w->textures.size()) - 1;
  }
}

Texture periodicTexture(int p, double width_m, double height_m, Rng* rng) {
  cv::Mat tile(p, p, CV_8U, cv::Scalar(static_cast<int>(rng->uniform(60, 190))));
  const int blocks = 3 + rng->uniformInt(0, 3);
  for (int i = 0; i < blocks; ++i) {
    const int w = rng->uniformInt(2, p / 2), h = rng->uniformInt(2, p / 2);
    const int x = rng->uniformInt(0, p - w), y = rng->uniformInt(0, p - h);
    tile(cv::Rect(x, y, w, h)).setTo(cv::Scalar(rng->uniformInt(0, 255)));
  }
  const int nx = pow2Cover(width_m, kRepetitiveTexelM, p);
  const int ny = pow2Cover(height_m, kRepetitiveTexelM, p);
  cv::Mat level;
  cv::repeat(tile, ny / p, nx / p, level);
  return textureFromImage(level, kRepetitiveTexelM, kRepetitiveTexelM);
}

void makeRepetitive(World* w, double s, uint64_t seed) {
  if (s <= 0.0) return;
  Rng rng = Rng::derive(seed, 0x72657065ULL);
  for (const FaceRef& f : staticFaces(w)) {
    const bool periodic = rng.uniform() < s;
    const int p = 8 << rng.uniformInt(0, 2);
    Rng tile_rng = Rng::derive(seed, 0x74696c65ULL, static_cast<uint64_t>(*f.texture));
    if (!periodic) continue;
    // A face's texture may be shared (photos): each periodic face gets its own.
    const double fw = std::isfinite(f.width_m) ? f.width_m : 1e9;
    const double fh = std::isfinite(f.height_m) ? f.height_m : 1e9;
    w->textures.push_back(periodicTexture(p, fw, fh, &tile_rng));
    *f.texture = static_cast<int>(w->textures.size()) - 1;
  }
}

}  // namespace gvio::sim
