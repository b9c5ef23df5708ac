#pragma once
// SEA-RAFT (Wang, Lipson, Deng, ECCV 2024) in LibTorch, written from the official model's
// description (../shared/searaft/SPEC.md): the same layers, the same parameter names, the same
// arithmetic at inference; two exact re-arrangements make it fast on a CPU:
//  - BatchNorm (eval mode) is folded into the preceding convolution once at load time;
//  - the correlation pyramid is never materialized: bilinear sampling of corr(p, .) equals the
//    bilinear combination of the dot products of fmap1(p) with the 4 integer neighbours in
//    fmap2, and the 81 window points of one pixel share their sub-pixel weights, so each level
//    costs (2r+2)^2 dot products per pixel instead of an all-pairs (hw)^2 volume.
// Only convex upsampling of the iterations the caller asks for is computed (the last by
// default). This header is the only one of gvio that needs LibTorch; keep it inside
// gvio/learned.
#include <ATen/ATen.h>

#include <string>
#include <utility>
#include <vector>

#include "gvio/learned/safetensors.hpp"

namespace gvio::searaft {

// Mirrors the official JSON configs (config/eval/*.json): S = resnet18 depth, M = resnet34
// depth, L = M with 12 iterations. The other fields are the same in every release.
struct ModelConfig {
  std::string name = "S";
  int blocks[3] = {2, 2, 2};      // BasicBlocks per encoder stage (resnet18: 2,2,2; 34: 3,4,6)
  int initial_dim = 64;
  int block_dims[3] = {64, 128, 256};
  int dim = 128;
  int radius = 4;
  int corr_levels = 4;
  int num_blocks = 2;             // ConvNeXt blocks in the update
  double var_min = 0.0, var_max = 10.0;
  int iters = 4;                  // the config's default iteration count
};
// "S" | "M" | "L" (case-insensitive); throws std::invalid_argument otherwise.
ModelConfig modelConfig(const std::string& name);

// Per-pass intermediates, filled only when a trace is passed (parity tests, debugging).
struct Trace {
  at::Tensor init_conv_out, fmap1, fmap2;
  std::vector<at::Tensor> corr;       // lookup fed to iteration k (k = 1..iters)
  std::vector<at::Tensor> flow_head;  // raw flow_head output of step k (k = 0..iters)
  std::vector<at::Tensor> flow8;      // 1/8-res flow after step k
  std::vector<at::Tensor> net;        // hidden state after iteration k (k = 1..iters)
};

// Wall time of each part of one forward pass (ms).
struct Timing {
  double context = 0, features = 0, pyramid = 0, lookup = 0, update = 0, heads = 0, upsample = 0;
  double total() const { return context + features + pyramid + lookup + update + heads + upsample; }
};

struct NetOutput {
  // Upsampled predictions (padded size) of the requested steps; index = step (0 = the
  // direct-regression init); undefined tensors for steps not requested.
  std::vector<at::Tensor> flow;  // [N,2,H,W]
  std::vector<at::Tensor> info;  // [N,4,H,W]
  Timing timing;
};

class Network {
 public:
  explicit Network(const ModelConfig& cfg);

  const ModelConfig& config() const { return cfg_; }
  // Official state_dict names and the shapes this architecture needs (BatchNorm
  // num_batches_tracked included; the downsample.1 aliases of bn3 are not listed).
  std::vector<std::pair<std::string, std::vector<int64_t>>> parameterShapes() const;
  // Loads every parameter by its official name. Accepts Hub files (downsample.1 aliases
  // absent, __metadata__ naming them) and full state dicts (both names present). Missing,
  // unexpected or mis-shaped tensors are reported together in one std::runtime_error.
  void load(const SafetensorsFile& file);
  // BatchNorm folded into the preceding convolutions at load (the default; GVIO_SEARAFT_FOLD=0
  // turns it off process-wide): an exact re-arrangement that changes only float rounding.
  // Call before load(). Off: conv then BN, the official arithmetic (the parity test).
  void setFoldBatchNorm(bool fold) { fold_bn_ = fold; }
  bool loaded() const { return loaded_; }

  // Feature encoder on normalized padded images [N,3,H,W] in [-1,1] -> [N,256,H/8,W/8].
  at::Tensor features(const at::Tensor& img) const;
  // Full forward on normalized padded images. fmap1/fmap2 may be given (precomputed
  // features(), e.g. cached per frame) or undefined. `upsample_steps`: which steps to
  // upsample (empty = the last only).
  NetOutput forward(const at::Tensor& img1, const at::Tensor& img2, int iters,
                    const std::vector<int>& upsample_steps = {}, at::Tensor fmap1 = {},
                    at::Tensor fmap2 = {}, Trace* trace = nullptr) const;

  // Correlation lookup (exposed for tests): fmap1 [1,C,h,w], pyramid of fmap2 levels
  // [1,C,h_i,w_i], coords [1,2,h,w] (x, y at 1/8 resolution) -> [1, levels*(2r+1)^2, h, w]
  // with the official channel order (x offset outer, y offset inner).
  at::Tensor corrLookup(const at::Tensor& fmap1, const std::vector<at::Tensor>& pyramid,
                        const at::Tensor& coords) const;
  std::vector<at::Tensor> corrPyramid(const at::Tensor& fmap2) const;
  // Convex upsampling of flow (x8) and info with the 576-channel mask (already x0.25).
  static std::pair<at::Tensor, at::Tensor> upsample(const at::Tensor& flow8,
                                                    const at::Tensor& info8,
                                                    const at::Tensor& mask);

 private:
  struct BN;
  struct Conv {
    at::Tensor w, b;  // raw (as loaded)
    at::Tensor fw, fb;  // inference weights (BN folded when followed by a BN)
    int stride = 1, pad = 0, groups = 1;
    bool channels_last = false;  // NHWC through oneDNN (else NCHW through at::conv2d)
    const BN* bn = nullptr;     // BatchNorm applied after the convolution when not folded
    at::Tensor operator()(const at::Tensor& x) const;
  };
  struct BN {
    at::Tensor w, b, mean, var, nbt;
  };
  struct Block {
    Conv conv1, conv2, down;
    BN bn1, bn2, bn3;
    bool has_down = false;
  };
  struct Encoder {
    Conv conv1;
    BN bn1;
    std::vector<Block> layers[3];
    Conv final_conv;
  };
  struct ConvNext {
    at::Tensor gamma, ln_w, ln_b, pw1_w, pw1_b, pw2_w, pw2_b;
    Conv dw, final;
    Conv pw1, pw2;     // the Linear layers as 1x1 convolutions (built at load time)
    at::Tensor gamma4;  // gamma as [1,C,1,1]
  };

  void initShapes();
  void registerAll(std::vector<std::pair<std::string, at::Tensor*>>* out,
                   std::vector<std::vector<int64_t>>* shapes);
  void fold();
  at::Tensor encode(const Encoder& e, const at::Tensor& x) const;
  at::Tensor update(const at::Tensor& net, const at::Tensor& inp_ctx, const at::Tensor& corr,
                    const at::Tensor& flow8) const;

  ModelConfig cfg_;
  Encoder cnet_, fnet_;
  Conv init_conv_, up0_, up2_, fh0_, fh2_;
  Conv convc1_, convc2_, convf1_, convf2_, conv_;
  std::vector<ConvNext> refine_;
  bool loaded_ = false;
  bool fold_bn_ = true;
};

}  // namespace gvio::searaft
