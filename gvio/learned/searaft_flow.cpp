#include "gvio/learned/searaft_flow.hpp"

#include <ATen/Parallel.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <thread>

#include "gvio/core/install_dir.hpp"

namespace gvio::searaft {

std::string missingWeightsMessage(const std::string& path) {
  return "SEA-RAFT weights not found: '" + path +
         "' (relative paths: from the working directory, then from the gvio checkout).\n"
         "  gvio ships models/searaft_xs_sim.safetensors (XS, trained on simulated stereo).\n"
         "  Set searaft.weights (or --weights) to a safetensors checkpoint of the official\n"
         "  release. Published models (https://huggingface.co/MemorySlices/<name>, file\n"
         "  model.safetensors): Tartan480x640-S, Tartan480x640-M, Tartan-C368x496-S/M,\n"
         "  Tartan-C-T432x960-S/M, Tartan-C-T-TSKH432x960-S/M, Tartan-C-T-TSKH-kitti432x960-S/M,\n"
         "  Tartan-C-T-TSKH-spring540x960-S/M (S = --model S; M weights run as M, or L = 12\n"
         "  iterations). A .pth from the Google-Drive release converts once with the Python\n"
         "  snippet in docs/learned.md (nothing in gvio runs Python).";
}

void uncertaintyFromInfo(const cv::Mat& info, const ModelConfig& cfg, double norm_eps,
                         double px_scale, cv::Mat* sigma, cv::Mat* sigma_hat, cv::Mat* variance) {
  CV_Assert(info.type() == CV_32FC4);
  cv::Mat s(info.size(), CV_32FC1), v(info.size(), CV_32FC1);
  const double ps2 = px_scale * px_scale;
  for (int y = 0; y < info.rows; ++y) {
    const cv::Vec4f* in = info.ptr<cv::Vec4f>(y);
    float* so = s.ptr<float>(y);
    float* vo = v.ptr<float>(y);
    for (int x = 0; x < info.cols; ++x) {
      const double a0 = in[x][0], a1 = in[x][1];
      const double m = std::max(a0, a1);
      const double e0 = std::exp(a0 - m), e1 = std::exp(a1 - m);
      const double p0 = e0 / (e0 + e1), p1 = e1 / (e0 + e1);
      const double lb0 = std::clamp<double>(in[x][2], 0.0, cfg.var_max);
      const double lb1 = std::clamp<double>(in[x][3], cfg.var_min, 0.0);
      so[x] = static_cast<float>(p0 * lb0 + p1 * lb1);
      vo[x] = static_cast<float>(ps2 * 2.0 * (p0 * std::exp(2 * lb0) + p1 * std::exp(2 * lb1)));
    }
  }
  double mn = 0, mx = 0;
  cv::minMaxLoc(s, &mn, &mx);
  if (sigma_hat) *sigma_hat = (s - mn) / (mx - mn + norm_eps);
  if (sigma) *sigma = s;
  if (variance) *variance = v;
}

at::Tensor imageToTensor(const cv::Mat& img) {
  cv::Mat rgb;
  if (img.type() == CV_8UC1) cv::cvtColor(img, rgb, cv::COLOR_GRAY2RGB);
  else if (img.type() == CV_8UC3) cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB);
  else throw std::invalid_argument("SEA-RAFT: images must be 8-bit gray or BGR");
  const at::Tensor t = at::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, at::kByte);
  return t.permute({2, 0, 1}).unsqueeze(0).to(at::kFloat).contiguous();
}

std::string resolveWeightsPath(const std::string& path) {
  if (path.empty() || std::ifstream(path).good() || path[0] == '/') return path;
#ifdef GVIO_REPO_DIR
  const std::string in_repo = std::string(GVIO_REPO_DIR) + "/" + path;
  if (std::ifstream(in_repo).good()) return in_repo;
#endif
  // An installed gvio (cmake --install): <prefix>/bin/gvio, <prefix>/share/gvio/models/...
  if (const std::string share = installedShareDir(); !share.empty()) {
    const std::string installed = share + "/" + path;
    if (std::ifstream(installed).good()) return installed;
  }
  return path;
}

std::string modelOfWeights(const SafetensorsFile& file, const std::string& model) {
  std::string m = model;
  for (char& c : m) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!m.empty() && m != "AUTO") return model;
  const auto it = file.metadata().find("gvio_model");
  return it != file.metadata().end() ? it->second : "S";
}

FlowEngine::FlowEngine(const std::string& weights, const std::string& model,
                       const FlowOptions& opt)
    : opt_(opt) {
  const std::string weights_path = resolveWeightsPath(weights);
  if (weights_path.empty() || !std::ifstream(weights_path).good())
    throw std::runtime_error(missingWeightsMessage(weights));
  const SafetensorsFile file = SafetensorsFile::read(weights_path);
  auto net = std::make_shared<Network>(modelConfig(modelOfWeights(file, model)));
  net->load(file);
  net_ = net;
}

void setThreads(int threads) {
  // Debian's LibTorch starts with one intra-op thread; 0 = every core.
  const int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (at::get_num_threads() != n) at::set_num_threads(n);
}

FlowEngine::FlowEngine(std::shared_ptr<const Network> net, const FlowOptions& opt)
    : net_(std::move(net)), opt_(opt) {
  if (!net_ || !net_->loaded()) throw std::invalid_argument("FlowEngine: network not loaded");
}

FlowEngine::Prepared FlowEngine::prepare(const at::Tensor& raw) const {
  Prepared p;
  at::Tensor x = raw;
  if (opt_.scale != 0) {
    const double s = std::ldexp(1.0, opt_.scale);
    const int64_t h = static_cast<int64_t>(std::floor(raw.size(2) * s));
    const int64_t w = static_cast<int64_t>(std::floor(raw.size(3) * s));
    if (h < 1 || w < 1) throw std::invalid_argument("SEA-RAFT: scale leaves an empty image");
    x = at::upsample_bilinear2d(raw, {h, w}, false, s, s);
  }
  x = 2.0 * (x / 255.0) - 1.0;
  p.H = x.size(2), p.W = x.size(3);
  auto padFor = [](int64_t n) {
    int64_t pad = (8 - n % 8) % 8;
    if (n + pad < 128) pad = 128 - n;  // the 4-level pyramid needs 1/8 sizes >= 16
    return pad;
  };
  const int64_t ph = padFor(p.H), pw = padFor(p.W);
  p.top = ph / 2, p.left = pw / 2;
  p.img = (ph || pw) ? at::replication_pad2d(x, {p.left, pw - p.left, p.top, ph - p.top})
                     : x.contiguous();
  return p;
}

namespace {

uint64_t imageHash(const cv::Mat& m) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](uint64_t v) {
    h ^= v;
    h *= 1099511628211ull;
  };
  mix(static_cast<uint64_t>(m.rows));
  mix(static_cast<uint64_t>(m.cols));
  mix(static_cast<uint64_t>(m.type()));
  const size_t row = m.cols * m.elemSize();
  for (int y = 0; y < m.rows; ++y) {
    const uint8_t* p = m.ptr<uint8_t>(y);
    size_t x = 0;
    for (; x + 8 <= row; x += 8) {
      uint64_t v;
      std::memcpy(&v, p + x, 8);
      mix(v);
    }
    for (; x < row; ++x) mix(p[x]);
  }
  return h;
}

// Crops the padding and undoes the resize: [1,C,Hp,Wp] -> [1,C,h0,w0].
at::Tensor finish(const at::Tensor& t, int64_t top, int64_t left, int64_t H, int64_t W, int scale,
                  int64_t h0, int64_t w0, bool is_flow) {
  at::Tensor c = t.narrow(2, top, H).narrow(3, left, W);
  if (scale == 0) return c.contiguous();
  const double s = std::ldexp(1.0, -scale);
  if (!is_flow) return at::adaptive_avg_pool2d(c, {h0, w0});  // mode 'area'
  const bool exact = static_cast<int64_t>(std::floor(H * s)) == h0 &&
                     static_cast<int64_t>(std::floor(W * s)) == w0;
  at::Tensor r = exact ? at::upsample_bilinear2d(c, {h0, w0}, false, s, s)
                       : at::upsample_bilinear2d(c, {h0, w0}, false);
  return r * s;
}

cv::Mat toMat(const at::Tensor& t) {  // [1,C,H,W] -> HxW, C channels
  const at::Tensor hwc = t[0].permute({1, 2, 0}).contiguous();
  const int C = static_cast<int>(t.size(1));
  cv::Mat m(static_cast<int>(t.size(2)), static_cast<int>(t.size(3)), CV_32FC(C));
  std::memcpy(m.data, hwc.data_ptr<float>(), m.total() * m.elemSize());
  return m;
}

}  // namespace

at::Tensor FlowEngine::cachedFeatures(const cv::Mat& img, const Prepared& p) {
  if (opt_.feature_cache <= 0) return {};
  const uint64_t key = imageHash(img);
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->first == key) {
      ++cache_hits_;
      cache_.splice(cache_.begin(), cache_, it);
      return it->second;
    }
  at::Tensor f = net_->features(p.img);
  cache_.emplace_front(key, f);
  while (static_cast<int>(cache_.size()) > opt_.feature_cache) cache_.pop_back();
  return f;
}

void FlowEngine::prime(const cv::Mat& img) {
  std::lock_guard<std::mutex> lock(mutex_);
  at::NoGradGuard no_grad;
  cachedFeatures(img, prepare(imageToTensor(img)));
}

FlowResult FlowEngine::compute(const cv::Mat& a, const cv::Mat& b, double norm_eps) {
  if (a.size() != b.size()) throw std::invalid_argument("SEA-RAFT: images differ in size");
  std::lock_guard<std::mutex> lock(mutex_);
  at::NoGradGuard no_grad;
  const auto t0 = std::chrono::steady_clock::now();
  Timing feat;
  const Prepared pa = prepare(imageToTensor(a)), pb = prepare(imageToTensor(b));
  at::Tensor f1, f2;
  if (opt_.iters > 0 && opt_.feature_cache > 0) {
    const auto tf = std::chrono::steady_clock::now();
    f1 = cachedFeatures(a, pa);
    f2 = cachedFeatures(b, pb);
    feat.features = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tf).count();
  }
  const NetOutput o = net_->forward(pa.img, pb.img, opt_.iters, {opt_.iters}, f1, f2);
  last_timing_ = o.timing;
  last_timing_.features += feat.features;
  const size_t k = static_cast<size_t>(opt_.iters);
  FlowResult r;
  r.flow = toMat(finish(o.flow[k], pa.top, pa.left, pa.H, pa.W, opt_.scale, a.rows, a.cols, true));
  r.info = toMat(finish(o.info[k], pa.top, pa.left, pa.H, pa.W, opt_.scale, a.rows, a.cols, false));
  uncertaintyFromInfo(r.info, net_->config(), norm_eps, std::ldexp(1.0, -opt_.scale), &r.sigma,
                      &r.sigma_hat, &r.variance);
  const double all = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  last_prepost_ms_ = all - last_timing_.total();
  return r;
}

NetOutput FlowEngine::forwardTensors(const at::Tensor& img1, const at::Tensor& img2, int iters,
                                     Trace* trace) const {
  at::NoGradGuard no_grad;
  const Prepared p1 = prepare(img1), p2 = prepare(img2);
  std::vector<int> steps;
  for (int k = 0; k <= iters; ++k) steps.push_back(k);
  NetOutput o = net_->forward(p1.img, p2.img, iters, steps, {}, {}, trace);
  for (size_t k = 0; k < o.flow.size(); ++k) {
    o.flow[k] = finish(o.flow[k], p1.top, p1.left, p1.H, p1.W, opt_.scale, img1.size(2),
                       img1.size(3), true);
    o.info[k] = finish(o.info[k], p1.top, p1.left, p1.H, p1.W, opt_.scale, img1.size(2),
                       img1.size(3), false);
  }
  return o;
}

}  // namespace gvio::searaft
