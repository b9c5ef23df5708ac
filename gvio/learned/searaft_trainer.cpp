#include "gvio/learned/searaft_trainer.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace gvio::searaft {

double oneCycleLr(double max_lr, int total_steps, double pct_start, int step) {
  const double initial = max_lr / 25.0, final_lr = initial / 1e4;
  const double end1 = pct_start * total_steps - 1.0, end2 = total_steps - 1.0;
  const double s = step;
  if (s <= end1) return initial + (max_lr - initial) * (end1 > 0 ? s / end1 : 1.0);
  const double pct = std::min(1.0, (s - end1) / (end2 - end1));
  return max_lr + (final_lr - max_lr) * pct;
}

Trainer::Trainer(const TrainOptions& o, const ModelConfig& arch) : o_(o), net_(arch) {
  net_.initRandom(o.seed);
  for (const std::string& n : net_.learnable()) {
    m_[n] = at::zeros_like(net_.tensors().at(n)).detach();
    v_[n] = at::zeros_like(net_.tensors().at(n)).detach();
  }
}

StereoSample Trainer::drawBatch(const StereoDataset& data) const {
  std::seed_seq seq{static_cast<uint64_t>(o_.seed), static_cast<uint64_t>(step_)};
  std::mt19937_64 rng(seq);
  return data.batch(o_.batch, o_.aug, rng);
}

StepStats Trainer::train(const StereoSample& b) {
  StepStats st;
  st.lr = oneCycleLr(o_.lr, o_.steps + 100, o_.pct_start, step_);
  net_.setTraining(true);
  const TrainOutput out = net_.forward(normalize(b.img1), normalize(b.img2), o_.net_iters);
  const ModelConfig& c = net_.config();
  const LossResult lr = sequenceLoss(out, b.flow, b.valid, o_.gamma, c.var_min, c.var_max);
  st.loss = lr.loss.item<double>();
  st.epe = lr.epe;
  st.valid_share = lr.valid_share;
  auto& T = net_.tensors();
  for (const std::string& n : net_.learnable()) T.at(n).mutable_grad() = at::Tensor();
  if (!std::isfinite(st.loss)) {
    st.skipped = true;
    ++step_;
    return st;
  }
  lr.loss.backward();
  at::NoGradGuard ng;
  double sq = 0;
  for (const std::string& n : net_.learnable()) {
    const at::Tensor& g = T.at(n).grad();
    if (g.defined()) sq += g.pow(2).sum().item<double>();
  }
  st.grad_norm = std::sqrt(sq);
  if (!std::isfinite(st.grad_norm)) {
    st.skipped = true;
    ++step_;
    return st;
  }
  // clip_grad_norm_(max_norm = clip): scale by clip / (norm + 1e-6) when that is < 1.
  const double coef = o_.clip / (st.grad_norm + 1e-6);
  // AdamW (torch.optim.AdamW, betas 0.9 / 0.999), bias-corrected, decoupled weight decay.
  const double b1 = 0.9, b2 = 0.999, t = step_ + 1;
  const double bc1 = 1 - std::pow(b1, t), bc2 = 1 - std::pow(b2, t);
  for (const std::string& n : net_.learnable()) {
    at::Tensor& p = T.at(n);
    at::Tensor g = p.grad();
    if (!g.defined()) g = at::zeros_like(p);
    if (coef < 1) g = g * coef;
    p.mul_(1 - st.lr * o_.wdecay);
    m_[n].mul_(b1).add_(g, 1 - b1);
    v_[n].mul_(b2).addcmul_(g, g, 1 - b2);
    const at::Tensor denom = (v_[n].sqrt() / std::sqrt(bc2)).add_(o_.epsilon);
    p.addcdiv_(m_[n], denom, -st.lr / bc1);
    p.mutable_grad() = at::Tensor();
  }
  ++step_;
  return st;
}

double Trainer::evalEpe(const StereoSample& b) {
  at::NoGradGuard ng;
  net_.setTraining(false);
  const TrainOutput out = net_.forward(normalize(b.img1), normalize(b.img2), o_.net_iters);
  const ModelConfig& c = net_.config();
  const double e = sequenceLoss(out, b.flow, b.valid, o_.gamma, c.var_min, c.var_max).epe;
  net_.setTraining(true);
  return e;
}

namespace {

StWriteTensor floatTensor(const std::string& name, const at::Tensor& t) {
  const at::Tensor c = t.detach().to(at::kFloat).contiguous();
  StWriteTensor w{
      name, StDtype::kF32, std::vector<int64_t>(c.sizes().begin(), c.sizes().end()), {}};
  const auto* p = static_cast<const uint8_t*>(c.data_ptr());
  w.bytes.assign(p, p + c.numel() * 4);
  return w;
}

void writeAtomically(const std::string& path, const std::vector<uint8_t>& bytes) {
  const std::string tmp = path + ".partial";
  {
    std::ofstream f(tmp, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

void Trainer::saveWeights(const std::string& path) const {
  writeAtomically(path,
                  writeSafetensors(net_.stateTensors(), {{"format", "pt"},
                                                         {"gvio_model", o_.model},
                                                         {"gvio_step", std::to_string(step_)}}));
}

void Trainer::saveCheckpoint(const std::string& path) const {
  std::vector<StWriteTensor> ts = net_.stateTensors();
  for (const std::string& n : net_.learnable()) {
    ts.push_back(floatTensor("adamw.exp_avg." + n, m_.at(n)));
    ts.push_back(floatTensor("adamw.exp_avg_sq." + n, v_.at(n)));
  }
  writeAtomically(path, writeSafetensors(ts, {{"gvio_model", o_.model},
                                              {"gvio_step", std::to_string(step_)},
                                              {"gvio_seed", std::to_string(o_.seed)}}));
}

void Trainer::loadCheckpoint(const std::string& path) {
  const SafetensorsFile f = SafetensorsFile::read(path);
  auto meta = [&](const std::string& k) {
    const auto it = f.metadata().find(k);
    if (it == f.metadata().end())
      throw std::runtime_error(path + ": not a gvio training checkpoint (no " + k + ")");
    return it->second;
  };
  if (meta("gvio_model") != o_.model)
    throw std::runtime_error(path + ": checkpoint of model " + meta("gvio_model") + ", not " +
                             o_.model);
  net_.load(f);
  for (const std::string& n : net_.learnable()) {
    auto get = [&](const std::string& name) {
      std::vector<float> v = f.floats(name);
      return at::from_blob(v.data(), net_.tensors().at(n).sizes(), at::kFloat).clone();
    };
    m_[n] = get("adamw.exp_avg." + n);
    v_[n] = get("adamw.exp_avg_sq." + n);
  }
  step_ = std::stoi(meta("gvio_step"));
}

}  // namespace gvio::searaft
