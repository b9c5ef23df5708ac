#pragma once
// SEA-RAFT as a dense flow engine for images: the official pre/post-processing around the
// network (gvio/learned/searaft_model.hpp) plus the paper's uncertainty (eq. 5-6).
//  - input: 8-bit gray (replicated to 3 channels, as the official loader does for gray
//    datasets) or BGR (converted to RGB), values 0..255, normalized to [-1,1] by the model;
//  - optional resize by 2^scale (bilinear, align_corners=False) for speed; the flow is resized
//    back and multiplied by 2^-scale, info resized with 'area' (official calc_flow);
//  - replicate padding to a multiple of 8, split floor(p/2) before / the rest after (the
//    official 'sintel' mode), and further to the 128x128 minimum the 4-level pyramid needs
//    (the official code raises there); outputs cropped back;
//  - the features of an image are cached by content, so a frame used in several pairs
//    (temporal k-1->k and k->k+1, stereo k) runs the feature encoder once.
#include <opencv2/core.hpp>

#include <list>
#include <mutex>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gvio/learned/searaft_model.hpp"

namespace gvio::searaft {

struct FlowOptions {
  int iters = 1;         // refinement iterations (the paper runs S with 1; configs use 4/12)
  int scale = 0;         // input resized by 2^scale (0 = full resolution, -1 = half)
  int feature_cache = 4; // images whose features are kept (0 = no caching)
};

// Per-pixel outputs at the input image's size.
struct FlowResult {
  cv::Mat flow;       // CV_32FC2: u (x) then v (y), px; a(x) ~ b(x + flow(x))
  cv::Mat info;       // CV_32FC4: the raw info channels (logit0, logit1, log b0, log b1)
  cv::Mat sigma;      // CV_32FC1: eq. 5, sum_k pi_k * clamp(log b_k) (the official heatmap)
  cv::Mat sigma_hat;  // CV_32FC1: eq. 6, min-max normalized sigma in [0,1]
  cv::Mat variance;   // CV_32FC1: per-axis mixture variance sum_k pi_k 2 b_k^2, input px^2
};

// sigma, sigma_hat and variance from raw info (CV_32FC4); `px_scale` multiplies b (for an
// input resized by 2^scale, b is in resized pixels: px_scale = 2^-scale).
void uncertaintyFromInfo(const cv::Mat& info, const ModelConfig& cfg, double norm_eps,
                         double px_scale, cv::Mat* sigma, cv::Mat* sigma_hat, cv::Mat* variance);

// 8-bit gray or BGR image -> [1,3,H,W] float32 RGB in 0..255.
at::Tensor imageToTensor(const cv::Mat& img);

// A relative weights path that does not exist from the working directory is looked up in the
// gvio checkout (so the shipped models/ file is found from anywhere), then under an installed
// gvio's share/gvio/ (beside <prefix>/bin); else returned as is.
std::string resolveWeightsPath(const std::string& path);
// `model` unless it is empty or "auto": then the file's __metadata__ gvio_model (written by
// gvio train), else "S" (the official releases carry no such key).
std::string modelOfWeights(const SafetensorsFile& file, const std::string& model);

class FlowEngine {
 public:
  // Loads the weights (throws with the path expected, the published names and how to convert a
  // .pth when the file is missing). model: S | M | L | XS | auto (see modelOfWeights).
  FlowEngine(const std::string& weights_path, const std::string& model, const FlowOptions& opt);
  FlowEngine(std::shared_ptr<const Network> net, const FlowOptions& opt);

  // Dense flow a -> b with the uncertainty. a and b: same size, 8-bit gray or BGR.
  FlowResult compute(const cv::Mat& a, const cv::Mat& b, double norm_eps = 1e-6);
  // The official forward on [1,3,H,W] float tensors in 0..255 (any size), every step
  // upsampled and cropped back: flows[k], infos[k] for k = 0..iters (parity tests, tools).
  NetOutput forwardTensors(const at::Tensor& img1, const at::Tensor& img2, int iters,
                           Trace* trace = nullptr) const;

  // Computes and caches an image's features (e.g. frame k before the pair (k, k+1)).
  void prime(const cv::Mat& img);
  void clearCache() {
    std::lock_guard<std::mutex> lock(mutex_);
    cache_.clear();
  }
  // Timing of the last compute() (network parts, ms) and its pre/post-processing (ms).
  const Timing& lastTiming() const { return last_timing_; }
  double lastPrePostMs() const { return last_prepost_ms_; }

  const Network& network() const { return *net_; }
  const FlowOptions& options() const { return opt_; }
  int cacheHits() const { return cache_hits_; }

 private:
  struct Prepared {
    at::Tensor img;              // normalized, resized, padded
    int64_t H = 0, W = 0;        // the network input size before padding
    int64_t top = 0, left = 0;   // padding offsets
  };
  Prepared prepare(const at::Tensor& raw) const;
  at::Tensor cachedFeatures(const cv::Mat& img, const Prepared& p);

  std::shared_ptr<const Network> net_;
  FlowOptions opt_;
  std::mutex mutex_;  // compute()/prime() may come from the front-end and the mapper threads
  std::list<std::pair<uint64_t, at::Tensor>> cache_;
  int cache_hits_ = 0;
  Timing last_timing_;
  double last_prepost_ms_ = 0;
};

// LibTorch intra-op threads: n > 0, or every core for 0 (Debian's LibTorch defaults to 1).
void setThreads(int threads);

// The message of the missing-weights error (also printed by `gvio flow`).
std::string missingWeightsMessage(const std::string& path);

}  // namespace gvio::searaft
