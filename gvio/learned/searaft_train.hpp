#pragma once
// The differentiable (training) formulation of SEA-RAFT: the same network as `Network` (the
// same official parameter names and shapes, `Network::parameterShapes()`), written with
// standard differentiable ATen ops as the official training code runs it:
//  - BatchNorm in training mode (batch statistics, running statistics updated with momentum
//    0.1), as the official `model.train()` does; eval mode uses the running statistics;
//  - the all-pairs correlation volume (fmap1^T pyramid(fmap2) / sqrt(C)) sampled by
//    grid_sample (bilinear, align_corners=True, zero padding);
//  - the flow fed to each refinement (and its lookup coordinates) detached, as official;
//  - convex upsampling of every step by unfold/softmax (the official upsample_data).
// Eval mode on the same weights equals `Network::forward` to float tolerance (tested).
#include <ATen/ATen.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "gvio/learned/safetensors.hpp"
#include "gvio/learned/searaft_model.hpp"

namespace gvio::searaft {

struct TrainOutput {
  std::vector<at::Tensor> flow;  // per step (0 = init): [N,2,H,W]
  std::vector<at::Tensor> info;  // per step: [N,4,H,W] raw info channels
};

class TrainNet {
 public:
  explicit TrainNet(const ModelConfig& cfg);

  const ModelConfig& config() const { return cfg_; }
  // The official initialisation without ImageNet weights (none can be downloaded here):
  // encoder convs kaiming-normal (fan_out, relu) with zero bias, BN weight 1 / bias 0 (and
  // running mean 0 / var 1), ConvNeXt gamma 1e-6, LayerNorm 1 / 0, every other conv and
  // linear PyTorch's default (uniform +-1/sqrt(fan_in) for weight and bias). Deterministic
  // for a seed.
  void initRandom(uint64_t seed);
  // Loads by official name (Hub layout or full state dict, as Network::load); throws one
  // std::runtime_error listing missing / mis-shaped tensors.
  void load(const SafetensorsFile& file);
  // Every tensor under its official name (parameters and BN buffers), `downsample.1` aliases
  // included (a full state dict, loadable by Network, gvio flow and the official code).
  std::vector<StWriteTensor> stateTensors() const;

  // All tensors by name (BN buffers included) and the names of the learnable ones.
  std::map<std::string, at::Tensor>& tensors() { return t_; }
  const std::map<std::string, at::Tensor>& tensors() const { return t_; }
  const std::vector<std::string>& learnable() const { return learnable_; }

  // Converts every floating tensor (tests: double precision for gradient checks).
  void toDtype(at::ScalarType t);
  void setTraining(bool on) { training_ = on; }
  bool training() const { return training_; }

  // Normalized images [N,3,H,W] in [-1,1], H and W multiples of 8 with H/8, W/8 >= 2^(levels)
  // (the pyramid's coarsest level needs 2 cells). Returns every step, upsampled.
  TrainOutput forward(const at::Tensor& img1, const at::Tensor& img2, int iters);

  // Exposed for tests: the all-pairs lookup ([N,C,h,w] x pyramid -> [N,levels*(2r+1)^2,h,w]
  // in the official channel order) and the differentiable convex upsampling.
  at::Tensor corrLookup(const at::Tensor& fmap1, const std::vector<at::Tensor>& pyramid,
                        const at::Tensor& coords) const;
  static std::pair<at::Tensor, at::Tensor> upsample(const at::Tensor& flow8,
                                                    const at::Tensor& info8,
                                                    const at::Tensor& mask);

 private:
  const at::Tensor& P(const std::string& name) const;
  at::Tensor conv(const at::Tensor& x, const std::string& name, int stride, int pad,
                  int groups = 1) const;
  at::Tensor bn(const at::Tensor& x, const std::string& name);
  at::Tensor encode(const std::string& prefix, const at::Tensor& x);
  at::Tensor update(const at::Tensor& net, const at::Tensor& context, const at::Tensor& corr,
                    const at::Tensor& flow8) const;
  std::pair<at::Tensor, at::Tensor> head(const at::Tensor& net) const;  // (flow_head, mask)

  ModelConfig cfg_;
  std::vector<std::pair<std::string, std::vector<int64_t>>> shapes_;
  std::map<std::string, at::Tensor> t_;
  std::vector<std::string> learnable_;
  bool training_ = true;
};

// SEA-RAFT's loss (official core/loss.py + raft.py): per step i of n, per pixel and flow
// component d, the mixture-of-Laplace negative log-likelihood
//   nf = logsumexp_k(w_k) - logsumexp_k(w_k - log 2 - log b_k - |gt_d - pred_d| / b_k),
// w = info ch 0-1, log b_0 = clamp(ch 2, 0, var_max), log b_1 = clamp(ch 3, var_min, 0);
// mean over the elements whose pixel is valid (valid >= 0.5, |gt| < max_flow) and whose nf is
// finite; steps weighted gamma^(n-1-i). `valid` is [N,H,W].
struct LossResult {
  at::Tensor loss;  // scalar, differentiable
  double epe = 0;   // mean end-point error of the last step over valid pixels
  double valid_share = 0;
};
LossResult sequenceLoss(const TrainOutput& out, const at::Tensor& flow_gt, const at::Tensor& valid,
                        double gamma, double var_min, double var_max, double max_flow = 400.0);

}  // namespace gvio::searaft
