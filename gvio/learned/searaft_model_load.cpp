// SEA-RAFT's parameters: the registry of every stored tensor (names and shapes as in the
// official checkpoints) and loading them from safetensors.
#include "gvio/learned/searaft_model.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace gvio::searaft {

namespace {

// Collects (name, tensor slot, expected shape) for every stored parameter/buffer.
struct Registry {
  std::vector<std::pair<std::string, at::Tensor*>>* slots;
  std::vector<std::vector<int64_t>>* shapes;
  void add(const std::string& name, at::Tensor* t, std::vector<int64_t> shape) {
    if (slots) slots->emplace_back(name, t);
    if (shapes) shapes->push_back(std::move(shape));
  }
};

std::string shapeStr(const std::vector<int64_t>& s) {
  std::string r = "[";
  for (size_t i = 0; i < s.size(); ++i) r += (i ? "x" : "") + std::to_string(s[i]);
  return r + "]";
}

}  // namespace

void Network::registerAll(std::vector<std::pair<std::string, at::Tensor*>>* out,
                          std::vector<std::vector<int64_t>>* shapes) {
  Registry R{out, shapes};
  auto conv = [&](const std::string& p, Conv* c, int64_t o, int64_t i, int64_t k) {
    R.add(p + ".weight", &c->w, {o, i, k, k});
    R.add(p + ".bias", &c->b, {o});
  };
  auto bn = [&](const std::string& p, BN* b, int64_t c) {
    R.add(p + ".weight", &b->w, {c});
    R.add(p + ".bias", &b->b, {c});
    R.add(p + ".running_mean", &b->mean, {c});
    R.add(p + ".running_var", &b->var, {c});
    R.add(p + ".num_batches_tracked", &b->nbt, {});
  };
  const int64_t out_dim = 2 * cfg_.dim;
  for (int ei = 0; ei < 2; ++ei) {
    Encoder& e = ei == 0 ? cnet_ : fnet_;
    const std::string p = ei == 0 ? "cnet." : "fnet.";
    conv(p + "conv1", &e.conv1, cfg_.initial_dim, ei == 0 ? 6 : 3, 7);
    bn(p + "bn1", &e.bn1, cfg_.initial_dim);
    int64_t in = cfg_.initial_dim;
    for (int s = 0; s < 3; ++s) {
      const int64_t d = cfg_.block_dims[s];
      for (size_t b = 0; b < e.layers[s].size(); ++b) {
        Block& bl = e.layers[s][b];
        const std::string q = p + "layer" + std::to_string(s + 1) + "." + std::to_string(b) + ".";
        conv(q + "conv1", &bl.conv1, d, in, 3);
        conv(q + "conv2", &bl.conv2, d, d, 3);
        bn(q + "bn1", &bl.bn1, d);
        bn(q + "bn2", &bl.bn2, d);
        if (bl.has_down) {
          bn(q + "bn3", &bl.bn3, d);
          conv(q + "downsample.0", &bl.down, d, in, 1);
        }
        in = d;
      }
    }
    conv(p + "final_conv", &e.final_conv, out_dim, cfg_.block_dims[2], 1);
  }
  const int64_t dim = cfg_.dim;
  conv("init_conv", &init_conv_, 2 * dim, 2 * dim, 3);
  conv("upsample_weight.0", &up0_, 2 * dim, dim, 3);
  conv("upsample_weight.2", &up2_, 64 * 9, 2 * dim, 1);
  conv("flow_head.0", &fh0_, 2 * dim, dim, 3);
  conv("flow_head.2", &fh2_, 6, 2 * dim, 3);
  const int64_t corr_ch = cfg_.corr_levels * (2 * cfg_.radius + 1) * (2 * cfg_.radius + 1);
  conv("update_block.encoder.convc1", &convc1_, 2 * dim, corr_ch, 1);
  conv("update_block.encoder.convc2", &convc2_, dim + dim / 2, 2 * dim, 3);
  conv("update_block.encoder.convf1", &convf1_, dim, 2, 7);
  conv("update_block.encoder.convf2", &convf2_, dim / 2, dim, 3);
  conv("update_block.encoder.conv", &conv_, dim - 2, dim + dim / 2 + dim / 2, 3);
  const int64_t cin = 3 * dim;
  for (size_t i = 0; i < refine_.size(); ++i) {
    ConvNext& r = refine_[i];
    const std::string q = "update_block.refine." + std::to_string(i) + ".";
    R.add(q + "gamma", &r.gamma, {cin});
    conv(q + "dwconv", &r.dw, cin, 1, 7);
    R.add(q + "norm.weight", &r.ln_w, {cin});
    R.add(q + "norm.bias", &r.ln_b, {cin});
    R.add(q + "pwconv1.weight", &r.pw1_w, {4 * dim, cin});
    R.add(q + "pwconv1.bias", &r.pw1_b, {4 * dim});
    R.add(q + "pwconv2.weight", &r.pw2_w, {cin, 4 * dim});
    R.add(q + "pwconv2.bias", &r.pw2_b, {cin});
    conv(q + "final", &r.final, dim, cin, 1);
  }
}

std::vector<std::pair<std::string, std::vector<int64_t>>> Network::parameterShapes() const {
  std::vector<std::pair<std::string, at::Tensor*>> slots;
  std::vector<std::vector<int64_t>> shapes;
  const_cast<Network*>(this)->registerAll(&slots, &shapes);
  std::vector<std::pair<std::string, std::vector<int64_t>>> out;
  for (size_t i = 0; i < slots.size(); ++i) out.emplace_back(slots[i].first, shapes[i]);
  return out;
}

void Network::load(const SafetensorsFile& file) {
  std::vector<std::pair<std::string, at::Tensor*>> slots;
  std::vector<std::vector<int64_t>> shapes;
  registerAll(&slots, &shapes);
  // bn3 <-> downsample.1: the same module registered twice by the official BasicBlock.
  auto alias = [](const std::string& name) {
    const auto pos = name.find(".bn3.");
    if (pos != std::string::npos) return name.substr(0, pos) + ".downsample.1." + name.substr(pos + 5);
    const auto d = name.find(".downsample.1.");
    if (d != std::string::npos) return name.substr(0, d) + ".bn3." + name.substr(d + 14);
    return std::string();
  };
  std::set<std::string> used;
  std::vector<std::string> missing, misshaped;
  for (size_t i = 0; i < slots.size(); ++i) {
    const std::string& name = slots[i].first;
    std::string src = name;
    if (!file.has(src)) {
      auto m = file.metadata().find(name);
      if (m != file.metadata().end() && file.has(m->second)) src = m->second;
      else if (!alias(name).empty() && file.has(alias(name))) src = alias(name);
      else {
        missing.push_back(name);
        continue;
      }
    }
    used.insert(src);
    const StEntry& e = file.entry(src);
    if (e.shape != shapes[i]) {
      misshaped.push_back(name + " (file " + shapeStr(e.shape) + ", model " + shapeStr(shapes[i]) + ")");
      continue;
    }
    static const std::string kNbt = "num_batches_tracked";
    if (name.size() > kNbt.size() &&
        name.compare(name.size() - kNbt.size(), kNbt.size(), kNbt) == 0) {
      *slots[i].second = at::zeros({}, at::kLong);  // unused at inference
      continue;
    }
    std::vector<float> v = file.floats(src);
    *slots[i].second = at::from_blob(v.data(), shapes[i], at::kFloat).clone();
  }
  std::vector<std::string> unexpected;
  for (const auto& [name, e] : file.entries()) {
    (void)e;
    if (used.count(name)) continue;
    // The alias of a tensor we loaded (full state dicts carry both names).
    const std::string a = alias(name);
    if (!a.empty() && used.count(a)) continue;
    unexpected.push_back(name);
  }
  if (!missing.empty() || !unexpected.empty() || !misshaped.empty()) {
    std::ostringstream os;
    os << "SEA-RAFT weights " << file.path() << " do not match model " << cfg_.name << ":";
    auto list = [&](const char* what, const std::vector<std::string>& v) {
      if (v.empty()) return;
      os << "\n  " << v.size() << " " << what << ":";
      for (size_t i = 0; i < v.size() && i < 20; ++i) os << " " << v[i];
      if (v.size() > 20) os << " ...";
    };
    list("missing", missing);
    list("unexpected", unexpected);
    list("mis-shaped", misshaped);
    if (!missing.empty() && cfg_.name == "S" && !misshaped.empty())
      os << "\n  (an M/L checkpoint loaded as S? pass --model M)";
    throw std::runtime_error(os.str());
  }
  fold();
  loaded_ = true;
}

}  // namespace gvio::searaft
