#include "gvio/learned/searaft_train.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace gvio::searaft {

namespace {

bool endsWith(const std::string& s, const std::string& t) {
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}
bool isBuffer(const std::string& n) {
  return endsWith(n, ".running_mean") || endsWith(n, ".running_var") ||
         endsWith(n, ".num_batches_tracked");
}
// bn3 <-> downsample.1: one module registered under two names by the official BasicBlock.
std::string bnAlias(const std::string& name) {
  const auto pos = name.find(".bn3.");
  if (pos == std::string::npos) return {};
  return name.substr(0, pos) + ".downsample.1." + name.substr(pos + 5);
}
int64_t numel(const std::vector<int64_t>& s) {
  int64_t n = 1;
  for (int64_t d : s) n *= d;
  return n;
}

}  // namespace

TrainNet::TrainNet(const ModelConfig& cfg) : cfg_(cfg) {
  shapes_ = Network(cfg).parameterShapes();
  for (const auto& [name, shape] : shapes_) {
    t_[name] = endsWith(name, ".num_batches_tracked") ? at::zeros({}, at::kLong)
                                                      : at::zeros(shape, at::kFloat);
    if (!isBuffer(name)) learnable_.push_back(name);
  }
  initRandom(0);
}

void TrainNet::initRandom(uint64_t seed) {
  at::NoGradGuard ng;
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  std::map<std::string, int64_t> fan_in;
  for (const auto& [name, shape] : shapes_)
    if (endsWith(name, ".weight") && shape.size() >= 2) fan_in[name] = numel(shape) / shape[0];
  for (const auto& [name, shape] : shapes_) {
    at::Tensor& t = t_[name];
    const bool encoder = name.rfind("cnet.", 0) == 0 || name.rfind("fnet.", 0) == 0;
    if (endsWith(name, ".num_batches_tracked") || endsWith(name, ".running_mean")) {
      t.zero_();
    } else if (endsWith(name, ".running_var") || endsWith(name, ".norm.weight")) {
      t.fill_(1.0);
    } else if (endsWith(name, ".norm.bias")) {
      t.zero_();
    } else if (endsWith(name, ".gamma")) {
      t.fill_(1e-6);
    } else if (shape.size() == 1 && encoder) {
      // Encoder biases (conv and BN) 0, BN weights 1.
      t.fill_(endsWith(name, ".weight") ? 1.0 : 0.0);
    } else if (encoder && shape.size() == 4) {
      const double fan_out = static_cast<double>(numel(shape) / shape[1]);
      t.copy_(at::randn(shape, gen, at::kFloat) * std::sqrt(2.0 / fan_out));
    } else {
      // PyTorch's default Conv2d / Linear init: kaiming_uniform(a = sqrt(5)) = U(+-1/sqrt(fan_in)),
      // the bias from the same bound.
      const std::string w =
          endsWith(name, ".bias") ? name.substr(0, name.size() - 5) + ".weight" : name;
      const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in.at(w)));
      t.copy_(at::rand(shape, gen, at::kFloat) * (2 * bound) - bound);
    }
  }
  for (const std::string& n : learnable_) t_[n].set_requires_grad(true);
}

void TrainNet::load(const SafetensorsFile& file) {
  at::NoGradGuard ng;
  std::vector<std::string> missing, misshaped;
  for (const auto& [name, shape] : shapes_) {
    std::string src = name;
    if (!file.has(src)) {
      const auto m = file.metadata().find(name);
      if (m != file.metadata().end() && file.has(m->second))
        src = m->second;
      else if (!bnAlias(name).empty() && file.has(bnAlias(name)))
        src = bnAlias(name);
      else {
        missing.push_back(name);
        continue;
      }
    }
    if (file.entry(src).shape != shape) {
      misshaped.push_back(name);
      continue;
    }
    if (endsWith(name, ".num_batches_tracked")) {
      const StEntry& e = file.entry(src);
      int64_t v = 0;
      if (e.dtype == StDtype::kI64) std::memcpy(&v, file.data(e), 8);
      t_[name] = at::full({}, v, at::kLong);
      continue;
    }
    std::vector<float> v = file.floats(src);
    t_[name] = at::from_blob(v.data(), shape, at::kFloat).clone();
    if (!isBuffer(name)) t_[name].set_requires_grad(true);
  }
  if (!missing.empty() || !misshaped.empty()) {
    std::ostringstream os;
    os << "SEA-RAFT weights " << file.path() << " do not match model " << cfg_.name << ": "
       << missing.size() << " missing, " << misshaped.size() << " mis-shaped";
    for (size_t i = 0; i < missing.size() && i < 10; ++i) os << " " << missing[i];
    for (size_t i = 0; i < misshaped.size() && i < 10; ++i) os << " " << misshaped[i];
    throw std::runtime_error(os.str());
  }
}

std::vector<StWriteTensor> TrainNet::stateTensors() const {
  std::vector<StWriteTensor> out;
  for (const auto& [name, shape] : shapes_) {
    const at::Tensor t = t_.at(name).detach().contiguous();
    StWriteTensor w{name, t.scalar_type() == at::kLong ? StDtype::kI64 : StDtype::kF32, shape, {}};
    const auto* p = static_cast<const uint8_t*>(t.data_ptr());
    w.bytes.assign(p, p + t.numel() * static_cast<int64_t>(t.element_size()));
    out.push_back(w);
    if (!bnAlias(name).empty()) {
      w.name = bnAlias(name);
      out.push_back(std::move(w));
    }
  }
  return out;
}

void TrainNet::toDtype(at::ScalarType t) {
  at::NoGradGuard ng;
  for (auto& [name, v] : t_) {
    if (v.scalar_type() == at::kLong) continue;
    v = v.detach().to(t);
    if (!isBuffer(name)) v.set_requires_grad(true);
  }
}

const at::Tensor& TrainNet::P(const std::string& name) const {
  const auto it = t_.find(name);
  if (it == t_.end()) throw std::logic_error("SEA-RAFT train: no tensor " + name);
  return it->second;
}

at::Tensor TrainNet::conv(const at::Tensor& x, const std::string& name, int stride, int pad,
                          int groups) const {
  return at::conv2d(x, P(name + ".weight"), P(name + ".bias"), {stride, stride}, {pad, pad}, {1, 1},
                    groups);
}

at::Tensor TrainNet::bn(const at::Tensor& x, const std::string& name) {
  if (training_) {
    at::NoGradGuard ng;
    t_[name + ".num_batches_tracked"].add_(1);
  }
  return at::batch_norm(x, P(name + ".weight"), P(name + ".bias"), P(name + ".running_mean"),
                        P(name + ".running_var"), training_, 0.1, 1e-5, false);
}

at::Tensor TrainNet::encode(const std::string& p, const at::Tensor& x) {
  at::Tensor y = at::relu(bn(conv(x, p + "conv1", 2, 3), p + "bn1"));
  int in = cfg_.initial_dim;
  for (int s = 0; s < 3; ++s)
    for (int b = 0; b < cfg_.blocks[s]; ++b) {
      const std::string q = p + "layer" + std::to_string(s + 1) + "." + std::to_string(b) + ".";
      const int stride = (s > 0 && b == 0) ? 2 : 1;
      const bool down = b == 0 && (stride != 1 || in != cfg_.block_dims[s]);
      at::Tensor r = at::relu(bn(conv(y, q + "conv1", stride, 1), q + "bn1"));
      r = at::relu(bn(conv(r, q + "conv2", 1, 1), q + "bn2"));  // ReLU before the addition
      const at::Tensor sc = down ? bn(conv(y, q + "downsample.0", stride, 0), q + "bn3") : y;
      y = at::relu(r + sc);
      in = cfg_.block_dims[s];
    }
  return conv(y, p + "final_conv", 1, 0);
}

at::Tensor TrainNet::update(const at::Tensor& net, const at::Tensor& context,
                            const at::Tensor& corr, const at::Tensor& flow8) const {
  const std::string e = "update_block.encoder.";
  at::Tensor cor = at::relu(conv(corr, e + "convc1", 1, 0));
  cor = at::relu(conv(cor, e + "convc2", 1, 1));
  at::Tensor flo = at::relu(conv(flow8, e + "convf1", 1, 3));
  flo = at::relu(conv(flo, e + "convf2", 1, 1));
  const at::Tensor mo = at::relu(conv(at::cat({cor, flo}, 1), e + "conv", 1, 1));
  const at::Tensor inp = at::cat({context, mo, flow8}, 1);
  const int64_t cin = 3 * cfg_.dim;
  at::Tensor h = net;
  for (int i = 0; i < cfg_.num_blocks; ++i) {
    const std::string q = "update_block.refine." + std::to_string(i) + ".";
    const at::Tensor x = at::cat({h, inp}, 1);
    at::Tensor y = conv(x, q + "dwconv", 1, 3, static_cast<int>(cin)).permute({0, 2, 3, 1});
    y = at::layer_norm(y, {cin}, P(q + "norm.weight"), P(q + "norm.bias"), 1e-6);
    y = at::linear(at::gelu(at::linear(y, P(q + "pwconv1.weight"), P(q + "pwconv1.bias"))),
                   P(q + "pwconv2.weight"), P(q + "pwconv2.bias"));
    y = (y * P(q + "gamma")).permute({0, 3, 1, 2});
    h = conv(x + y, q + "final", 1, 0);
  }
  return h;
}

std::pair<at::Tensor, at::Tensor> TrainNet::head(const at::Tensor& net) const {
  const at::Tensor fh = conv(at::relu(conv(net, "flow_head.0", 1, 1)), "flow_head.2", 1, 1);
  const at::Tensor mask =
      conv(at::relu(conv(net, "upsample_weight.0", 1, 1)), "upsample_weight.2", 1, 0) * 0.25;
  return {fh, mask};
}

at::Tensor TrainNet::corrLookup(const at::Tensor& fmap1, const std::vector<at::Tensor>& pyramid,
                                const at::Tensor& coords) const {
  const int64_t N = fmap1.size(0), C = fmap1.size(1), h = fmap1.size(2), w = fmap1.size(3);
  const int r = cfg_.radius, win = 2 * r + 1;
  // Window offsets in the official channel order: k = a*win + b is (dx, dy) = (a-r, b-r).
  const at::Tensor d = at::arange(-r, r + 1, fmap1.options());
  const at::Tensor delta =
      at::stack({d.view({win, 1}).expand({win, win}), d.view({1, win}).expand({win, win})}, -1)
          .reshape({1, win * win, 2});
  const at::Tensor f1 = fmap1.reshape({N, C, h * w}).transpose(1, 2);  // [N,hw,C]
  const at::Tensor c = coords.permute({0, 2, 3, 1}).reshape({N * h * w, 1, 2});
  std::vector<at::Tensor> levels;
  for (size_t l = 0; l < pyramid.size(); ++l) {
    const at::Tensor& f2 = pyramid[l];
    const int64_t hl = f2.size(2), wl = f2.size(3);
    const at::Tensor vol =
        at::bmm(f1, f2.reshape({N, C, hl * wl})).reshape({N * h * w, 1, hl, wl}) /
        std::sqrt(static_cast<double>(C));
    const at::Tensor xy = c / static_cast<double>(1 << l) + delta;  // [Nhw, win^2, 2]
    const at::Tensor scale =
        at::tensor({2.0 / static_cast<double>(wl - 1), 2.0 / static_cast<double>(hl - 1)})
            .to(fmap1.scalar_type());
    const at::Tensor grid = (xy * scale - 1.0).unsqueeze(1);       // [Nhw,1,win^2,2]
    const at::Tensor s = at::grid_sampler(vol, grid, 0, 0, true);  // bilinear, zeros, corners
    levels.push_back(s.reshape({N, h, w, win * win}).permute({0, 3, 1, 2}));
  }
  return at::cat(levels, 1);
}

std::pair<at::Tensor, at::Tensor> TrainNet::upsample(const at::Tensor& flow8,
                                                     const at::Tensor& info8,
                                                     const at::Tensor& mask) {
  const int64_t N = flow8.size(0), H = flow8.size(2), W = flow8.size(3);
  const at::Tensor m = at::softmax(mask.view({N, 1, 9, 8, 8, H, W}), 2);
  auto up = [&](const at::Tensor& x) {
    const int64_t C = x.size(1);
    const at::Tensor u = at::im2col(x, {3, 3}, {1, 1}, {1, 1}, {1, 1}).view({N, C, 9, 1, 1, H, W});
    return (m * u).sum(2).permute({0, 1, 4, 2, 5, 3}).reshape({N, C, 8 * H, 8 * W});
  };
  return {up(flow8 * 8.0), up(info8)};
}

TrainOutput TrainNet::forward(const at::Tensor& img1, const at::Tensor& img2, int iters) {
  const int64_t H = img1.size(2), W = img1.size(3);
  const int64_t min_side = 8LL << cfg_.corr_levels;
  if (H % 8 || W % 8 || H < min_side || W < min_side)
    throw std::invalid_argument("SEA-RAFT train: image size " + std::to_string(W) + "x" +
                                std::to_string(H) + " must be multiples of 8 and at least " +
                                std::to_string(min_side));
  const int64_t dim = cfg_.dim;
  TrainOutput out;
  const at::Tensor c = conv(encode("cnet.", at::cat({img1, img2}, 1)), "init_conv", 1, 1);
  at::Tensor net = c.narrow(1, 0, dim);
  const at::Tensor context = c.narrow(1, dim, dim);
  auto [fh, mask] = head(net);
  at::Tensor flow8 = fh.narrow(1, 0, 2);
  auto emit = [&](const at::Tensor& f8, const at::Tensor& info8, const at::Tensor& mk) {
    auto [f, i] = upsample(f8, info8, mk);
    out.flow.push_back(f);
    out.info.push_back(i);
  };
  emit(flow8, fh.narrow(1, 2, 4), mask);
  if (iters == 0) return out;
  const at::Tensor fmap1 = encode("fnet.", img1), fmap2 = encode("fnet.", img2);
  std::vector<at::Tensor> pyr{fmap2};
  for (int i = 1; i < cfg_.corr_levels; ++i) {
    const at::Tensor& p = pyr.back();
    pyr.push_back(at::upsample_bilinear2d(p, {p.size(2) / 2, p.size(3) / 2}, false, 0.5, 0.5));
  }
  const int64_t N = img1.size(0), h = flow8.size(2), w = flow8.size(3);
  const at::Tensor grid = at::stack({at::arange(w, img1.options()).view({1, w}).expand({h, w}),
                                     at::arange(h, img1.options()).view({h, 1}).expand({h, w})},
                                    0)
                              .unsqueeze(0)
                              .expand({N, 2, h, w});
  for (int k = 1; k <= iters; ++k) {
    flow8 = flow8.detach();
    const at::Tensor corr = corrLookup(fmap1, pyr, grid + flow8);
    net = update(net, context, corr, flow8);
    std::tie(fh, mask) = head(net);
    flow8 = flow8 + fh.narrow(1, 0, 2);
    emit(flow8, fh.narrow(1, 2, 4), mask);
  }
  return out;
}

LossResult sequenceLoss(const TrainOutput& out, const at::Tensor& flow_gt, const at::Tensor& valid,
                        double gamma, double var_min, double var_max, double max_flow) {
  const at::Tensor mag = flow_gt.pow(2).sum(1).sqrt();
  const at::Tensor ok = ((valid >= 0.5) & (mag < max_flow)).unsqueeze(1);  // [N,1,H,W]
  const size_t n = out.flow.size();
  at::Tensor loss = at::zeros({}, flow_gt.options());
  for (size_t i = 0; i < n; ++i) {
    const at::Tensor& info = out.info[i];
    const at::Tensor weight = info.narrow(1, 0, 2);
    const at::Tensor log_b =
        at::stack({info.select(1, 2).clamp(0.0, var_max), info.select(1, 3).clamp(var_min, 0.0)},
                  1);  // [N,2k,H,W]
    // term2 [N,2d,2k,H,W] = |e_d| / b_k; term1 [N,2k,H,W].
    const at::Tensor term2 =
        (flow_gt - out.flow[i]).abs().unsqueeze(2) * at::exp(-log_b).unsqueeze(1);
    const at::Tensor term1 = weight - std::log(2.0) - log_b;
    const at::Tensor nf =
        at::logsumexp(weight, {1}, true) - at::logsumexp(term1.unsqueeze(1) - term2, {2});
    const at::Tensor mask = ok & at::isfinite(nf.detach());
    const at::Tensor cnt = mask.sum().clamp_min(1).to(flow_gt.scalar_type());
    const double wi = std::pow(gamma, static_cast<double>(n - 1 - i));
    loss = loss + wi * at::where(mask, nf, at::zeros_like(nf)).sum() / cnt;
  }
  LossResult r;
  r.loss = loss;
  const at::Tensor okp = ok.squeeze(1);
  const double cnt = okp.sum().item<double>();
  r.valid_share = cnt / static_cast<double>(okp.numel());
  const at::Tensor epe = (out.flow.back().detach() - flow_gt).pow(2).sum(1).sqrt();
  r.epe = cnt > 0 ? at::where(okp, epe, at::zeros_like(epe)).sum().item<double>() / cnt : 0.0;
  return r;
}

}  // namespace gvio::searaft
