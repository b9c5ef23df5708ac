#include "gvio/sim/texture.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "gvio/sim/rng.hpp"

namespace gvio::sim {
namespace {

int pow2Texels(double extent_m, double texel_m) {
  int n = 16;
  while (n < 2048 && n * texel_m < extent_m) n *= 2;
  return n;
}

// Canvas in metric coordinates: pixel (x, y) covers u in [x tu, (x+1) tu).
struct Canvas {
  cv::Mat img;  // CV_32F albedo
  double tu, tv;
  cv::Point px(double u, double v) const {
    return {static_cast<int>(std::lround(u / tu)), static_cast<int>(std::lround(v / tv))};
  }
  double width() const { return img.cols * tu; }
  double height() const { return img.rows * tv; }
  void rect(double u0, double v0, double u1, double v1, double value) {
    cv::rectangle(img, px(u0, v0), px(u1, v1), cv::Scalar(value), cv::FILLED);
  }
};

// Value noise with cells of `cell_m` (bicubic upsampling of Gaussian cells), added with `amp`.
void addNoise(Canvas* c, double cell_m, double amp, Rng* rng) {
  const int w = std::max(2, static_cast<int>(c->width() / cell_m) + 1);
  const int h = std::max(2, static_cast<int>(c->height() / cell_m) + 1);
  cv::Mat small(h, w, CV_32F);
  // Uniform cells with the variance of N(0, amp^2): no transcendental per cell (textures have
  // millions of them), and the bicubic upsampling makes the field look Gaussian anyway.
  const double k = amp * std::sqrt(12.0);
  for (int y = 0; y < h; ++y) {
    float* row = small.ptr<float>(y);
    for (int x = 0; x < w; ++x) row[x] = static_cast<float>(k * (rng->uniform() - 0.5));
  }
  if (w >= c->img.cols && h >= c->img.rows) {
    c->img += small(cv::Rect(0, 0, c->img.cols, c->img.rows));
    return;
  }
  cv::Mat big;
  cv::resize(small, big, c->img.size(), 0, 0, cv::INTER_CUBIC);
  c->img += big;
}

// Small dark/light marks (scuffs, screws, stains): corners at the centimetre scale.
void addSpeckles(Canvas* c, double per_m2, double size_lo, double size_hi, Rng* rng) {
  const int n = static_cast<int>(per_m2 * c->width() * c->height());
  for (int i = 0; i < n; ++i) {
    const double u = rng->uniform(0, c->width()), v = rng->uniform(0, c->height());
    const double s = rng->uniform(size_lo, size_hi);
    const double val = rng->uniform() < 0.5 ? rng->uniform(0.05, 0.3) : rng->uniform(0.7, 0.95);
    c->rect(u, v, u + s * rng->uniform(0.5, 2.0), v + s, val);
  }
}

void checkerBlock(Canvas* c, double u0, double v0, double u1, double v1, double cell, Rng* rng) {
  for (double v = v0; v < v1 - 1e-9; v += cell) {
    for (double u = u0; u < u1 - 1e-9; u += cell) {
      const bool dark =
          (static_cast<int>((u - u0) / cell + 0.5) + static_cast<int>((v - v0) / cell + 0.5)) % 2;
      c->rect(u, v, std::min(u + cell, u1), std::min(v + cell, v1),
              dark ? rng->uniform(0.08, 0.25) : rng->uniform(0.75, 0.95));
    }
  }
}

void textBlock(Canvas* c, double u0, double v0, double u1, double v1, double glyph_m, double ink,
               Rng* rng) {
  static const char kChars[] = "ABCDEFGHKLMNPRSTUVWXYZ0123456789#+=/";
  const double line = glyph_m * 1.6;
  const double scale = glyph_m / c->tv / 22.0;  // Hershey simplex caps are ~22 px at scale 1
  const int thick = std::max(1, static_cast<int>(std::lround(scale * 2.0)));
  for (double v = v0 + line; v < v1; v += line) {
    std::string s;
    const int len = static_cast<int>((u1 - u0) / (glyph_m * 0.9));
    for (int i = 0; i < len; ++i) {
      s += rng->uniform() < 0.15 ? ' ' : kChars[rng->uniformInt(0, sizeof(kChars) - 2)];
    }
    cv::putText(c->img, s, c->px(u0, v), cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(ink), thick,
                cv::LINE_AA);
  }
}

void bricks(Canvas* c, Rng* rng) {
  const double bh = rng->uniform(0.055, 0.09), bw = rng->uniform(0.19, 0.3), mortar = 0.012;
  const double base = rng->uniform(0.35, 0.6);
  c->img.setTo(rng->uniform(0.7, 0.85));
  int row = 0;
  for (double v = 0; v < c->height(); v += bh, ++row) {
    for (double u = (row % 2) * -0.5 * bw; u < c->width(); u += bw) {
      c->rect(u + mortar, v + mortar, u + bw, v + bh, base + 0.15 * rng->normal());
    }
  }
  addNoise(c, 0.02, 0.03, rng);
}

void poster(Canvas* c, double u0, double v0, double w, double h, Rng* rng) {
  c->rect(u0 - 0.02, v0 - 0.02, u0 + w + 0.02, v0 + h + 0.02, rng->uniform(0.05, 0.2));
  c->rect(u0, v0, u0 + w, v0 + h, rng->uniform(0.6, 0.95));
  switch (rng->uniformInt(0, 3)) {
    case 0:
      checkerBlock(c, u0, v0, u0 + w, v0 + h, rng->uniform(0.04, 0.12), rng);
      break;
    case 1:
      textBlock(c, u0 + 0.03, v0, u0 + w - 0.03, v0 + h, rng->uniform(0.03, 0.08),
                rng->uniform(0.0, 0.25), rng);
      break;
    case 2:
      for (int i = 0; i < 12; ++i) {
        const cv::Point p = c->px(u0 + rng->uniform(0.1, 0.9) * w, v0 + rng->uniform(0.1, 0.9) * h);
        cv::circle(c->img, p, static_cast<int>(rng->uniform(0.02, 0.12) * std::min(w, h) / c->tu),
                   cv::Scalar(rng->uniform(0.0, 1.0)), cv::FILLED, cv::LINE_AA);
      }
      break;
    default:
      for (int i = 0; i < 10; ++i) {
        const double a = rng->uniform(0, 0.8) * w, b = rng->uniform(0, 0.8) * h;
        c->rect(u0 + a, v0 + b, u0 + a + rng->uniform(0.05, 0.2) * w,
                v0 + b + rng->uniform(0.05, 0.2) * h, rng->uniform(0.0, 1.0));
      }
  }
}

void facade(Canvas* c, Rng* rng) {
  c->img.setTo(rng->uniform(0.45, 0.75));
  addNoise(c, 0.5, 0.05, rng);
  addNoise(c, 0.03, 0.03, rng);
  const double floor_h = rng->uniform(3.0, 3.6), win_w = rng->uniform(0.9, 1.5);
  const double pitch = win_w + rng->uniform(0.8, 2.0), win_h = rng->uniform(1.2, 1.7);
  const double frame = 0.06, glass = rng->uniform(0.1, 0.3);
  for (double v = floor_h * 0.35; v + win_h < c->height(); v += floor_h) {
    for (double u = 0.5 * pitch; u + win_w < c->width(); u += pitch) {
      c->rect(u - frame, v - frame, u + win_w + frame, v + win_h + frame, rng->uniform(0.8, 0.95));
      c->rect(u, v, u + win_w, v + win_h, glass + 0.08 * rng->normal());
      c->rect(u + win_w * 0.5 - 0.02, v, u + win_w * 0.5 + 0.02, v + win_h, 0.85);  // mullion
    }
  }
  for (int i = 0; i < 3; ++i) {  // shop signs
    const double u = rng->uniform(0, std::max(0.1, c->width() - 3)), v = rng->uniform(0.1, 0.4);
    c->rect(u, v, u + 2.5, v + 0.5, rng->uniform(0.1, 0.9));
    textBlock(c, u + 0.05, v, u + 2.45, v + 0.5, 0.2, rng->uniform(0.0, 1.0), rng);
  }
}

void fill(Canvas* c, TextureKind kind, Rng* rng) {
  switch (kind) {
    case TextureKind::kNoise:
      c->img.setTo(rng->uniform(0.4, 0.6));
      addNoise(c, 0.6, 0.10, rng);
      addNoise(c, 0.15, 0.10, rng);
      addNoise(c, 0.04, 0.08, rng);
      addSpeckles(c, 3.0, 0.02, 0.08, rng);
      break;
    case TextureKind::kBricks:
      bricks(c, rng);
      break;
    case TextureKind::kChecker:
      checkerBlock(c, 0, 0, c->width(), c->height(), rng->uniform(0.08, 0.3), rng);
      addNoise(c, 0.03, 0.02, rng);
      break;
    case TextureKind::kPosters: {
      c->img.setTo(rng->uniform(0.55, 0.75));
      addNoise(c, 1.0, 0.03, rng);
      const int n = static_cast<int>(c->width() * c->height() / 4.0) + 1;
      for (int i = 0; i < n; ++i) {
        const double w = rng->uniform(0.4, 1.2), h = rng->uniform(0.4, 1.2);
        poster(c, rng->uniform(0.1, std::max(0.2, c->width() - w - 0.1)),
               rng->uniform(0.3, std::max(0.4, std::min(c->height() - h - 0.1, 2.2))), w, h, rng);
      }
      break;
    }
    case TextureKind::kText:
      c->img.setTo(rng->uniform(0.75, 0.9));
      addNoise(c, 0.3, 0.04, rng);
      textBlock(c, 0.02, 0, c->width(), c->height(), rng->uniform(0.03, 0.09), 0.1, rng);
      break;
    case TextureKind::kPlain:
      c->img.setTo(rng->uniform(0.5, 0.8));
      addNoise(c, std::max(c->width(), c->height()), 0.03, rng);
      addNoise(c, 0.01, 0.004, rng);
      break;
    case TextureKind::kFacade:
      facade(c, rng);
      break;
    case TextureKind::kTiles: {
      const double tile = rng->uniform(0.3, 0.6);
      c->img.setTo(0.3);
      for (double v = 0; v < c->height(); v += tile)
        for (double u = 0; u < c->width(); u += tile)
          c->rect(u + 0.008, v + 0.008, u + tile, v + tile, rng->uniform(0.45, 0.7));
      addNoise(c, 0.02, 0.04, rng);
      addNoise(c, 1.5, 0.05, rng);
      addSpeckles(c, 1.0, 0.02, 0.1, rng);
      break;
    }
    case TextureKind::kAsphalt:
      c->img.setTo(0.32);
      addNoise(c, 0.015, 0.07, rng);
      addNoise(c, 0.1, 0.04, rng);
      addNoise(c, 1.0, 0.05, rng);
      addSpeckles(c, 0.5, 0.05, 0.4, rng);
      for (double u = 0; u < c->width(); u += 9.0) c->rect(u, 0.0, u + 3.0, 0.15, 0.9);
      break;
  }
}

}  // namespace

TextureKind parseTextureKind(const std::string& name) {
  static const std::pair<const char*, TextureKind> kNames[] = {
      {"noise", TextureKind::kNoise},     {"bricks", TextureKind::kBricks},
      {"checker", TextureKind::kChecker}, {"posters", TextureKind::kPosters},
      {"text", TextureKind::kText},       {"plain", TextureKind::kPlain},
      {"facade", TextureKind::kFacade},   {"tiles", TextureKind::kTiles},
      {"asphalt", TextureKind::kAsphalt}};
  for (const auto& [n, k] : kNames)
    if (name == n) return k;
  throw std::invalid_argument("unknown texture kind '" + name + "'");
}

Texture makeTexture(TextureKind kind, double width_m, double height_m, double texel_m, Rng* rng) {
  const int w = pow2Texels(width_m, texel_m), h = pow2Texels(height_m, texel_m);
  Canvas c{cv::Mat(h, w, CV_32F, cv::Scalar(0.5)), std::max(width_m / w, texel_m),
           std::max(height_m / h, texel_m)};
  fill(&c, kind, rng);
  cv::Mat level;
  c.img.convertTo(level, CV_8U, 255.0);
  return textureFromImage(level, c.tu, c.tv);
}

Texture textureFromImage(const cv::Mat& level0, double texel_u, double texel_v) {
  Texture t;
  t.texel_u = static_cast<float>(texel_u);
  t.texel_v = static_cast<float>(texel_v);
  cv::Mat level = level0;
  t.mean = static_cast<float>(cv::mean(level)[0] / 255.0);
  t.levels.push_back(level);
  while (level.cols > 1 || level.rows > 1) {
    cv::Mat next;
    cv::resize(level, next, cv::Size(std::max(1, level.cols / 2), std::max(1, level.rows / 2)), 0,
               0, cv::INTER_AREA);
    t.levels.push_back(next);
    level = next;
  }
  t.finalize();
  return t;
}

}  // namespace gvio::sim
