#include "gvio/learned/stereo_data.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/image_io.hpp"
#include "gvio/sim/truth.hpp"

namespace gvio::searaft {

namespace fs = std::filesystem;

StereoTruth stereoFlowTruth(const cv::Mat& depth, const StereoCalibration& rig) {
  const int H = depth.rows, W = depth.cols;
  const CameraModel& cam1 = rig.camera(1);
  const SE3 T = rig.T_c1_c0();
  cv::Mat zr(H, W, CV_32F, cv::Scalar(0)), ur(H, W, CV_32FC2, cv::Scalar(0, 0));
  cv::Mat zbuf(cam1.height(), cam1.width(), CV_32F,
               cv::Scalar(std::numeric_limits<float>::infinity()));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      Vec2 uv;
      Vec3 p;
      if (!sim::trueStereoMatch(depth, Vec2(x, y), rig, &uv, &p)) continue;
      const float z = static_cast<float>((T * p).z());
      zr.at<float>(y, x) = z;
      ur.at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
      // The right pixels around the match: floor and ceil of each coordinate (one pixel
      // when the match is integral, so nothing is dilated).
      // (1e-3 px of slack: a match at 49.9999 is the integer 50.)
      const double e = 1e-3;
      const int xs[2] = {static_cast<int>(std::floor(uv.x() + e)),
                         static_cast<int>(std::ceil(uv.x() - e))};
      const int ys[2] = {static_cast<int>(std::floor(uv.y() + e)),
                         static_cast<int>(std::ceil(uv.y() - e))};
      for (int yy : ys)
        for (int xx : xs) {
          if (xx < 0 || yy < 0 || xx >= zbuf.cols || yy >= zbuf.rows) continue;
          float& b = zbuf.at<float>(yy, xx);
          b = std::min(b, z);
        }
    }
  StereoTruth t;
  t.flow = cv::Mat(H, W, CV_32FC2, cv::Scalar(0, 0));
  t.valid = cv::Mat(H, W, CV_8U, cv::Scalar(0));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float z = zr.at<float>(y, x);
      if (!(z > 0)) continue;
      const cv::Vec2f uv = ur.at<cv::Vec2f>(y, x);
      const int xx = std::clamp(static_cast<int>(std::lround(uv[0])), 0, zbuf.cols - 1);
      const int yy = std::clamp(static_cast<int>(std::lround(uv[1])), 0, zbuf.rows - 1);
      if (z > zbuf.at<float>(yy, xx) * 1.01f + 0.01f) continue;  // occluded in the right view
      t.flow.at<cv::Vec2f>(y, x) =
          cv::Vec2f(uv[0] - static_cast<float>(x), uv[1] - static_cast<float>(y));
      t.valid.at<uint8_t>(y, x) = 1;
    }
  return t;
}

namespace {

double uni(std::mt19937_64& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}

struct Photo {
  double gain = 1, contrast = 1, gamma = 1;
};

Photo drawPhoto(const AugmentOptions& o, std::mt19937_64& rng) {
  Photo p;
  p.gain = uni(rng, 1 - o.gain, 1 + o.gain);
  p.contrast = uni(rng, 1 - o.contrast, 1 + o.contrast);
  const double g = uni(rng, -1.0, 1.0);
  p.gamma = g >= 0 ? 1 + g * o.gamma : 1.0 / (1 - g * o.gamma);
  return p;
}

// Float image 0..255: gain, contrast about the mean, gamma, clamped.
cv::Mat applyPhoto(const cv::Mat& img, const Photo& p) {
  cv::Mat f;
  img.convertTo(f, CV_32F, p.gain);
  const double mean = cv::mean(f)[0];
  f = (f - mean) * p.contrast + mean;
  f = cv::max(cv::min(f, 255.0), 0.0);
  if (p.gamma != 1.0) {
    f /= 255.0;
    cv::pow(f, p.gamma, f);
    f *= 255.0;
  }
  return f;
}

at::Tensor toTensor3(const cv::Mat& f) {  // CV_32F HxW -> [3,H,W]
  const at::Tensor t =
      at::from_blob(const_cast<float*>(f.ptr<float>()), {1, f.rows, f.cols}, at::kFloat);
  return t.expand({3, f.rows, f.cols}).clone();
}

}  // namespace

StereoSample augment(const cv::Mat& left, const cv::Mat& right, const StereoTruth& truth,
                     const AugmentOptions& o, std::mt19937_64& rng) {
  if (left.rows < o.crop_h || left.cols < o.crop_w)
    throw std::invalid_argument("training crop " + std::to_string(o.crop_h) + "x" +
                                std::to_string(o.crop_w) + " larger than the images");
  const int y0 = std::uniform_int_distribution<int>(0, left.rows - o.crop_h)(rng);
  const int x0 = std::uniform_int_distribution<int>(0, left.cols - o.crop_w)(rng);
  const cv::Rect roi(x0, y0, o.crop_w, o.crop_h);
  Photo p1, p2;
  if (uni(rng, 0, 1) < o.photo_prob) {
    p1 = drawPhoto(o, rng);
    p2 = uni(rng, 0, 1) < o.asymmetric_prob ? drawPhoto(o, rng) : p1;
  }
  cv::Mat a = applyPhoto(left(roi), p1), b = applyPhoto(right(roi), p2);
  for (cv::Mat* m : {&a, &b}) {
    const double sigma = uni(rng, 0, o.noise_max);
    cv::Mat n(m->size(), CV_32F);
    cv::theRNG().state = rng();
    cv::randn(n, 0.0, sigma);
    *m = cv::max(cv::min(*m + n, 255.0), 0.0);
  }
  if (uni(rng, 0, 1) < o.eraser_prob) {
    const float mean = static_cast<float>(cv::mean(b)[0]);
    const int k = std::uniform_int_distribution<int>(1, 2)(rng);
    for (int i = 0; i < k; ++i) {
      const int ex = std::uniform_int_distribution<int>(0, b.cols - 1)(rng);
      const int ey = std::uniform_int_distribution<int>(0, b.rows - 1)(rng);
      const int dx = std::uniform_int_distribution<int>(50, 99)(rng);
      const int dy = std::uniform_int_distribution<int>(50, 99)(rng);
      b(cv::Rect(ex, ey, std::min(dx, b.cols - ex), std::min(dy, b.rows - ey))).setTo(mean);
    }
  }
  StereoSample s;
  s.img1 = toTensor3(a);
  s.img2 = toTensor3(b);
  const cv::Mat fl = truth.flow(roi).clone();
  s.flow = at::from_blob(fl.data, {o.crop_h, o.crop_w, 2}, at::kFloat).permute({2, 0, 1}).clone();
  cv::Mat v;
  truth.valid(roi).convertTo(v, CV_32F);
  s.valid = at::from_blob(v.data, {o.crop_h, o.crop_w}, at::kFloat).clone();
  return s;
}

StereoDataset::StereoDataset(const std::vector<std::string>& dirs) {
  for (const std::string& d : dirs) {
    EurocReader reader(d);
    Seq s;
    s.mav0 = reader.mav0Dir();
    s.rig = reader.calibration().stereo;
    s.stamps = reader.frameTimes();
    if (s.stamps.empty()) throw std::runtime_error(d + ": no frames");
    const fs::path depth0 =
        fs::path(s.mav0) / "truth" / "depth" / (std::to_string(s.stamps[0]) + ".bin");
    if (!fs::exists(depth0))
      throw std::runtime_error(d + ": no depth truth (" + depth0.string() +
                               "); simulate with `gvio sim --truth`");
    seqs_.push_back(std::move(s));
  }
  if (seqs_.empty()) throw std::runtime_error("training data: no sequences given");
}

size_t StereoDataset::numFrames() const {
  size_t n = 0;
  for (const Seq& s : seqs_) n += s.stamps.size();
  return n;
}

void StereoDataset::load(size_t seq, size_t frame, cv::Mat* left, cv::Mat* right,
                         StereoTruth* truth, cv::Mat* depth) const {
  const Seq& s = seqs_.at(seq);
  const std::string name = std::to_string(s.stamps.at(frame));
  const fs::path m = s.mav0;
  const std::string lp = (m / "cam0" / "data" / (name + ".png")).string();
  const std::string rp = (m / "cam1" / "data" / (name + ".png")).string();
  *left = imageFileSupported(lp) ? cv::imread(lp, cv::IMREAD_GRAYSCALE) : cv::Mat();
  *right = imageFileSupported(rp) ? cv::imread(rp, cv::IMREAD_GRAYSCALE) : cv::Mat();
  if (left->empty() || right->empty())
    throw std::runtime_error((m / "cam0" / "data" / (name + ".png")).string() +
                             ": cannot read the stereo pair");
  const cv::Mat d = sim::readDepthImage((m / "truth" / "depth" / (name + ".bin")).string());
  *truth = stereoFlowTruth(d, s.rig);
  if (depth) *depth = d;
}

StereoSample StereoDataset::batch(int size, const AugmentOptions& opt, std::mt19937_64& rng) const {
  std::vector<at::Tensor> i1, i2, fl, va;
  const size_t total = numFrames();
  for (int b = 0; b < size; ++b) {
    size_t k = std::uniform_int_distribution<size_t>(0, total - 1)(rng), seq = 0;
    while (k >= seqs_[seq].stamps.size()) k -= seqs_[seq++].stamps.size();
    cv::Mat l, r;
    StereoTruth t;
    load(seq, k, &l, &r, &t);
    const StereoSample s = augment(l, r, t, opt, rng);
    i1.push_back(s.img1), i2.push_back(s.img2), fl.push_back(s.flow), va.push_back(s.valid);
  }
  return {at::stack(i1), at::stack(i2), at::stack(fl), at::stack(va)};
}

}  // namespace gvio::searaft
