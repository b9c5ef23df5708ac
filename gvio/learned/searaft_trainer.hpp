#pragma once
// The training loop's state for `gvio train`: the network (TrainNet), the official optimizer
// (AdamW, weight decay 1e-5, eps 1e-8, gradient-norm clip 1.0) and schedule (OneCycleLR over
// steps + 100 with pct_start 0.05, linear annealing, no momentum cycling: train.py), the
// checkpoint (weights + optimizer moments + step, so a resumed run continues exactly) and the
// batch draw (a generator seeded by (seed, step): a resumed run draws the same batches).
#include <ATen/ATen.h>

#include <cstdint>
#include <map>
#include <random>
#include <string>

#include "gvio/learned/searaft_train.hpp"
#include "gvio/learned/stereo_data.hpp"

namespace gvio::searaft {

struct TrainOptions {
  std::string model = "XS";
  int steps = 1000;  // planned optimizer steps (the schedule's length)
  int batch = 2;
  int net_iters = 4;  // refinement iterations per training forward (official: 4)
  double lr = 4e-4, wdecay = 1e-5, epsilon = 1e-8, clip = 1.0, gamma = 0.85;
  double pct_start = 0.05;
  uint64_t seed = 1;
  AugmentOptions aug;
};

// torch.optim.lr_scheduler.OneCycleLR(max_lr, total_steps, pct_start, anneal 'linear',
// div_factor 25, final_div_factor 1e4) at scheduler step `step`.
double oneCycleLr(double max_lr, int total_steps, double pct_start, int step);

struct StepStats {
  double loss = 0, epe = 0, lr = 0, grad_norm = 0, valid_share = 0;
  bool skipped = false;  // non-finite loss or gradient: no update
};

class Trainer {
 public:
  explicit Trainer(const TrainOptions& o) : Trainer(o, modelConfig(o.model)) {}
  // Any architecture (tests: a tiny one); o.model names it in checkpoints.
  Trainer(const TrainOptions& o, const ModelConfig& arch);
  TrainNet& net() { return net_; }
  const TrainOptions& options() const { return o_; }
  int step() const { return step_; }

  // The batch of step `step()`: drawn from a generator seeded by (seed, step).
  StereoSample drawBatch(const StereoDataset& data) const;
  // One optimizer step on a batch (images 0..255): forward in training mode, sequence loss,
  // backward, clip, AdamW at the schedule's rate; advances step().
  StepStats train(const StereoSample& batch);
  // Eval-mode EPE (last step, valid pixels) of a batch, no gradients.
  double evalEpe(const StereoSample& batch);

  // Official parameter names only (+ metadata gvio_model, gvio_step): loadable by gvio flow.
  void saveWeights(const std::string& path) const;
  // Weights + AdamW moments ("adamw.exp_avg.<name>", "adamw.exp_avg_sq.<name>") + step.
  void saveCheckpoint(const std::string& path) const;
  // Restores a checkpoint of the same model; throws naming the file otherwise.
  void loadCheckpoint(const std::string& path);

 private:
  static at::Tensor normalize(const at::Tensor& img) { return img * (2.0 / 255.0) - 1.0; }

  TrainOptions o_;
  TrainNet net_;
  std::map<std::string, at::Tensor> m_, v_;
  int step_ = 0;
};

}  // namespace gvio::searaft
