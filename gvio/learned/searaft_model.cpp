#include "gvio/learned/searaft_model.hpp"

#include "gvio/learned/tensor_allocator.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace gvio::searaft {

ModelConfig modelConfig(const std::string& name) {
  std::string n = name;
  for (char& c : n) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  ModelConfig c;
  c.name = n;
  if (n == "S") {
    c.blocks[0] = 2, c.blocks[1] = 2, c.blocks[2] = 2;
    c.iters = 4;
  } else if (n == "M" || n == "L") {
    c.blocks[0] = 3, c.blocks[1] = 4, c.blocks[2] = 6;
    c.iters = n == "M" ? 4 : 12;
  } else if (n == "XS") {
    // gvio's CPU model (not an official release): chosen by measurement, docs/learned.md.
    c.blocks[0] = 1, c.blocks[1] = 1, c.blocks[2] = 1;
    c.initial_dim = 32;
    c.block_dims[0] = 32, c.block_dims[1] = 64, c.block_dims[2] = 96;
    c.dim = 64;
    c.num_blocks = 1;
    c.iters = 4;
  } else {
    throw std::invalid_argument("SEA-RAFT model '" + name + "' unknown (expected S, M, L or XS)");
  }
  return c;
}

namespace {

// Accumulates the wall time since construction / the last lap into *slot.
struct Lap {
  std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
  void to(double* slot) {
    const auto now = std::chrono::steady_clock::now();
    *slot += std::chrono::duration<double, std::milli>(now - t).count();
    t = now;
  }
};

at::Tensor reluInPlace(at::Tensor t) { return t.relu_(); }

}  // namespace

Network::Network(const ModelConfig& cfg) : cfg_(cfg) {
  auto conv = [](Conv* c, int stride, int pad, int groups = 1) {
    c->stride = stride, c->pad = pad, c->groups = groups;
  };
  for (Encoder* e : {&cnet_, &fnet_}) {
    conv(&e->conv1, 2, 3);
    e->conv1.channels_last = true;  // same numbers as NCHW, 9x faster
    int in = cfg_.initial_dim;
    for (int s = 0; s < 3; ++s) {
      e->layers[s].resize(static_cast<size_t>(cfg_.blocks[s]));
      for (int b = 0; b < cfg_.blocks[s]; ++b) {
        Block& bl = e->layers[s][static_cast<size_t>(b)];
        const int stride = (s > 0 && b == 0) ? 2 : 1;
        conv(&bl.conv1, stride, 1);
        conv(&bl.conv2, 1, 1);
        bl.has_down = b == 0 && (stride != 1 || in != cfg_.block_dims[s]);
        conv(&bl.down, stride, 0);
        // 64 channels at 1/2 resolution: oneDNN's NCHW kernels run 4-5x slower than NHWC.
        // Elsewhere NCHW is as fast and its rounding is closer to the official model's
        // (NHWC 3x3 kernels err ~3x more against float64).
        bl.conv1.channels_last = bl.conv2.channels_last = s == 0;
        // The convolutions reading the 64-channel half-resolution map, too.
        if (s == 1 && b == 0) bl.conv1.channels_last = bl.down.channels_last = true;
        in = cfg_.block_dims[s];
      }
    }
    conv(&e->final_conv, 1, 0);
  }
  conv(&init_conv_, 1, 1);
  conv(&up0_, 1, 1);
  conv(&up2_, 1, 0);
  conv(&fh0_, 1, 1);
  conv(&fh2_, 1, 1);
  conv(&convc1_, 1, 0);
  conv(&convc2_, 1, 1);
  conv(&convf1_, 1, 3);
  conv(&convf2_, 1, 1);
  conv(&conv_, 1, 1);
  refine_.resize(static_cast<size_t>(cfg_.num_blocks));
  const int cin = cfg_.dim * 3;  // concat(net, context, motion)
  for (ConvNext& r : refine_) {
    conv(&r.dw, 1, 3, cin);
    conv(&r.final, 1, 0);
  }
}

void Network::fold() {
  auto fmt = [](const Conv& c) {
    return c.channels_last ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous;
  };
  auto plain = [&](Conv* c) {
    c->fw = c->w.contiguous(fmt(*c));
    c->fb = c->b;
  };
  static const bool kFoldAllowed = [] {
    const char* e = std::getenv("GVIO_SEARAFT_FOLD");
    return !(e && std::string(e) == "0");
  }();
  const bool fold_bn = kFoldAllowed && fold_bn_;
  auto withBn = [&](Conv* c, const BN& bn) {
    if (!fold_bn) {
      plain(c);
      c->bn = &bn;
      return;
    }
    // In double, rounded once to float: the folded layer differs from conv -> BN only by
    // float reassociation.
    const at::Tensor s = bn.w.to(at::kDouble) / at::sqrt(bn.var.to(at::kDouble) + 1e-5);
    c->fw = (c->w.to(at::kDouble) * s.view({-1, 1, 1, 1}))
                .to(at::kFloat)
                .contiguous(fmt(*c));
    c->fb = ((c->b.to(at::kDouble) - bn.mean.to(at::kDouble)) * s + bn.b.to(at::kDouble))
                .to(at::kFloat)
                .contiguous();
  };
  for (Encoder* e : {&cnet_, &fnet_}) {
    withBn(&e->conv1, e->bn1);
    for (auto& layer : e->layers)
      for (Block& b : layer) {
        withBn(&b.conv1, b.bn1);
        withBn(&b.conv2, b.bn2);
        if (b.has_down) withBn(&b.down, b.bn3);
      }
    plain(&e->final_conv);
  }
  for (Conv* c : {&init_conv_, &up0_, &up2_, &fh0_, &fh2_, &convc1_, &convc2_, &convf1_,
                  &convf2_, &conv_})
    plain(c);
  for (ConvNext& r : refine_) {
    plain(&r.dw);
    plain(&r.final);
    r.pw1.w = r.pw1_w.view({r.pw1_w.size(0), r.pw1_w.size(1), 1, 1});
    r.pw1.b = r.pw1_b;
    r.pw2.w = r.pw2_w.view({r.pw2_w.size(0), r.pw2_w.size(1), 1, 1});
    r.pw2.b = r.pw2_b;
    plain(&r.pw1);
    plain(&r.pw2);
    r.gamma4 = r.gamma.view({1, -1, 1, 1});
  }
}

namespace {

// NCHW <-> NHWC for float tensors by a tiled transpose of each image's (C x HW) matrix.
// LibTorch 1.13's own conversion (contiguous()/copy_) is 10-30x slower on these shapes
// (e.g. 314 ms for 2x64x240x376), which would cost more than the NHWC kernels save.
at::Tensor toLayout(const at::Tensor& x, bool channels_last) {
  const at::MemoryFormat f =
      channels_last ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous;
  if (x.is_contiguous(f)) return x;
  const at::MemoryFormat other =
      channels_last ? at::MemoryFormat::Contiguous : at::MemoryFormat::ChannelsLast;
  if (x.dim() != 4 || x.scalar_type() != at::kFloat || !x.is_contiguous(other))
    return x.contiguous(f);
  const int64_t N = x.size(0), C = x.size(1), HW = x.size(2) * x.size(3);
  at::Tensor out = at::empty(x.sizes(), x.options().memory_format(f));
  const float* src = x.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  // Source as rows x cols per image: NCHW = C x HW, NHWC = HW x C.
  const int64_t rows = channels_last ? C : HW, cols = channels_last ? HW : C;
  constexpr int64_t T = 32;
  const int64_t tiles_r = (rows + T - 1) / T, tiles_c = (cols + T - 1) / T;
  at::parallel_for(0, N * tiles_r * tiles_c, 16, [&](int64_t b, int64_t e) {
    for (int64_t t = b; t < e; ++t) {
      const int64_t n = t / (tiles_r * tiles_c), rt = (t / tiles_c) % tiles_r, ct = t % tiles_c;
      const float* s = src + n * rows * cols;
      float* d = dst + n * rows * cols;
      const int64_t r1 = std::min(rows, (rt + 1) * T), c1 = std::min(cols, (ct + 1) * T);
      for (int64_t r = rt * T; r < r1; ++r)
        for (int64_t c = ct * T; c < c1; ++c) d[c * rows + r] = s[r * cols + c];
    }
  });
  return out;
}

}  // namespace

at::Tensor Network::Conv::operator()(const at::Tensor& x) const {
  // oneDNN directly: at::conv2d sends 1x1 convolutions of a single image on one thread to a
  // plain GEMM at a fifth of the speed. NHWC where it is much faster (see the constructor).
  static const bool kOneDnn = at::hasMKLDNN();
  if (bn) {
    const at::Tensor y = at::conv2d(x, fw, fb, {stride, stride}, {pad, pad}, {1, 1}, groups);
    return at::batch_norm(y, bn->w, bn->b, bn->mean, bn->var, false, 0.1, 1e-5, false);
  }
  const at::MemoryFormat f =
      channels_last ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous;
  if (kOneDnn)
    return at::mkldnn_convolution(toLayout(x, channels_last), fw, fb, {pad, pad},
                                  {stride, stride}, {1, 1}, groups);
  return at::conv2d(x.contiguous(f), fw, fb, {stride, stride}, {pad, pad}, {1, 1}, groups);
}

at::Tensor Network::encode(const Encoder& e, const at::Tensor& x) const {
  at::Tensor y = reluInPlace(e.conv1(x));
  for (const auto& layer : e.layers)
    for (const Block& b : layer) {
      at::Tensor r = reluInPlace(b.conv1(y));
      r = reluInPlace(b.conv2(r));  // the official block applies ReLU before the addition
      // In place: LibTorch 1.13's out-of-place add of two channels-last tensors is ~70x
      // slower than add_ (110 ms vs 1.5 ms at 64x240x376).
      r.add_(toLayout(b.has_down ? b.down(y) : y, r.is_contiguous(at::MemoryFormat::ChannelsLast)));
      y = r.relu_();
    }
  return e.final_conv(y);
}

at::Tensor Network::features(const at::Tensor& img) const { return encode(fnet_, img); }

std::vector<at::Tensor> Network::corrPyramid(const at::Tensor& fmap2) const {
  std::vector<at::Tensor> pyr{fmap2};
  for (int i = 1; i < cfg_.corr_levels; ++i) {
    const at::Tensor& p = pyr.back();
    const int64_t h = p.size(2) / 2, w = p.size(3) / 2;  // floor, as F.interpolate(x0.5)
    pyr.push_back(at::upsample_bilinear2d(p, {h, w}, false, 0.5, 0.5));
  }
  return pyr;
}

namespace {

// Dot product of two float vectors; cloned for AVX2/FMA where the CPU has them.
__attribute__((target_clones("avx2", "default"))) float dotF(const float* a, const float* b,
                                                               int n) {
  float s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int i = 0;
  for (; i + 8 <= n; i += 8)
    for (int k = 0; k < 8; ++k) s[k] += a[i + k] * b[i + k];
  float t = ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]));
  for (; i < n; ++i) t += a[i] * b[i];
  return t;
}

}  // namespace

at::Tensor Network::corrLookup(const at::Tensor& fmap1, const std::vector<at::Tensor>& pyramid,
                               const at::Tensor& coords) const {
  const int64_t C = fmap1.size(1), h = fmap1.size(2), w = fmap1.size(3), hw = h * w;
  const int r = cfg_.radius, win = 2 * r + 1, nb = 2 * r + 2;
  const int L = static_cast<int>(pyramid.size());
  const float inv_sqrt_c = 1.0f / std::sqrt(static_cast<float>(C));
  // Channels-last copies: one contiguous C-vector per pixel.
  // (A no-op for the channels-last maps the encoder returns.)
  const at::Tensor f1 = fmap1.permute({0, 2, 3, 1}).reshape({hw, C}).contiguous();
  std::vector<at::Tensor> f2(L);
  std::vector<int64_t> hs(L), ws(L);
  for (int l = 0; l < L; ++l) {
    hs[l] = pyramid[l].size(2), ws[l] = pyramid[l].size(3);
    f2[l] = pyramid[l].permute({0, 2, 3, 1}).reshape({hs[l] * ws[l], C}).contiguous();
  }
  const at::Tensor cc = coords[0].contiguous();
  const float* cx = cc.data_ptr<float>();
  const float* cy = cx + hw;
  at::Tensor out = at::empty({1, L * win * win, h, w}, at::kFloat);
  float* o = out.data_ptr<float>();
  const float* p1 = f1.data_ptr<float>();
  at::parallel_for(0, hw, 16, [&](int64_t begin, int64_t end) {
    std::vector<float> D(static_cast<size_t>(nb * nb));
    for (int64_t p = begin; p < end; ++p) {
      const float* a = p1 + p * C;
      for (int l = 0; l < L; ++l) {
        const float scale = 1.0f / static_cast<float>(1 << l);
        const float x = cx[p] * scale, y = cy[p] * scale;
        float* ol = o + static_cast<int64_t>(l) * win * win * hw + p;
        if (!std::isfinite(x) || !std::isfinite(y)) {
          for (int k = 0; k < win * win; ++k) ol[k * hw] = 0.0f;
          continue;
        }
        const float fx0 = std::floor(x), fy0 = std::floor(y);
        const float fx = x - fx0, fy = y - fy0;
        const int64_t x0 = static_cast<int64_t>(fx0) - r, y0 = static_cast<int64_t>(fy0) - r;
        const float* base = f2[l].data_ptr<float>();
        // D[j][i] = <f1(p), f2(y0 + j, x0 + i)> / sqrt(C), zero outside the map.
        for (int j = 0; j < nb; ++j) {
          const int64_t yy = y0 + j;
          for (int i = 0; i < nb; ++i) {
            const int64_t xx = x0 + i;
            D[j * nb + i] = (yy < 0 || yy >= hs[l] || xx < 0 || xx >= ws[l])
                                ? 0.0f
                                : dotF(a, base + (yy * ws[l] + xx) * C, static_cast<int>(C)) *
                                      inv_sqrt_c;
          }
        }
        const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy,
                    w11 = fx * fy;
        // Official order: channel a*win + b samples x offset a-r (outer), y offset b-r.
        for (int ai = 0; ai < win; ++ai)
          for (int bi = 0; bi < win; ++bi) {
            const float* d = &D[bi * nb + ai];
            ol[(ai * win + bi) * hw] = w00 * d[0] + w01 * d[1] + w10 * d[nb] + w11 * d[nb + 1];
          }
      }
    }
  });
  return out;
}

std::pair<at::Tensor, at::Tensor> Network::upsample(const at::Tensor& flow8,
                                                    const at::Tensor& info8,
                                                    const at::Tensor& mask) {
  // Per output pixel (8y+i, 8x+j): softmax over the 9 mask channels k*64 + i*8 + j at cell
  // (y, x), then the weighted sum of the 3x3 neighbourhood of cells (zero outside, k row-major
  // over dy, dx), flow scaled by 8. The official unfold/softmax/sum/permute in one pass.
  const int64_t N = info8.size(0), C = info8.size(1), H = info8.size(2), W = info8.size(3);
  TORCH_CHECK(N == 1 && flow8.size(1) == 2 && mask.size(1) == 576, "upsample: unexpected shapes");
  const at::Tensor f = flow8.contiguous(), in = info8.contiguous(), m = mask.contiguous();
  at::Tensor uf = at::empty({1, 2, 8 * H, 8 * W}, at::kFloat);
  at::Tensor ui = at::empty({1, C, 8 * H, 8 * W}, at::kFloat);
  const float* fp = f.data_ptr<float>();
  const float* ip = in.data_ptr<float>();
  const float* mp = m.data_ptr<float>();
  float* ofp = uf.data_ptr<float>();
  float* oip = ui.data_ptr<float>();
  const int64_t HW = H * W, OW = 8 * W, OHW = 64 * HW;
  at::parallel_for(0, H, 1, [&](int64_t y0, int64_t y1) {
    std::vector<float> nb(static_cast<size_t>(9 * (2 + C)));
    for (int64_t y = y0; y < y1; ++y)
      for (int64_t x = 0; x < W; ++x) {
        for (int k = 0; k < 9; ++k) {
          const int64_t yy = y + k / 3 - 1, xx = x + k % 3 - 1;
          const bool in_map = yy >= 0 && yy < H && xx >= 0 && xx < W;
          const int64_t q = yy * W + xx;
          nb[k * (2 + C) + 0] = in_map ? 8.0f * fp[q] : 0.0f;
          nb[k * (2 + C) + 1] = in_map ? 8.0f * fp[HW + q] : 0.0f;
          for (int64_t c = 0; c < C; ++c) nb[k * (2 + C) + 2 + c] = in_map ? ip[c * HW + q] : 0.0f;
        }
        for (int i = 0; i < 8; ++i)
          for (int j = 0; j < 8; ++j) {
            float w[9], mx = -std::numeric_limits<float>::infinity();
            for (int k = 0; k < 9; ++k) {
              w[k] = mp[(k * 64 + i * 8 + j) * HW + y * W + x];
              mx = std::max(mx, w[k]);
            }
            float sum = 0.0f;
            for (int k = 0; k < 9; ++k) sum += (w[k] = std::exp(w[k] - mx));
            for (int k = 0; k < 9; ++k) w[k] /= sum;
            const int64_t o = (8 * y + i) * OW + 8 * x + j;
            for (int64_t c = 0; c < 2 + C; ++c) {
              float acc = 0.0f;
              for (int k = 0; k < 9; ++k) acc += w[k] * nb[k * (2 + C) + c];
              if (c < 2) ofp[c * OHW + o] = acc;
              else oip[(c - 2) * OHW + o] = acc;
            }
          }
      }
  });
  return {uf, ui};
}

at::Tensor Network::update(const at::Tensor& net, const at::Tensor& context,
                           const at::Tensor& corr, const at::Tensor& flow8) const {
  at::Tensor cor = reluInPlace(convc1_(corr));
  cor = reluInPlace(convc2_(cor));
  at::Tensor flo = reluInPlace(convf1_(flow8));
  flo = reluInPlace(convf2_(flo));
  at::Tensor mo = reluInPlace(conv_(at::cat({cor, flo}, 1)));
  const at::Tensor motion = at::cat({mo, flow8}, 1);
  const at::Tensor inp = at::cat({context, motion}, 1);
  at::Tensor h = net;
  const int64_t cin = 3 * cfg_.dim;
  for (const ConvNext& r : refine_) {
    const at::Tensor x = at::cat({h, inp}, 1).contiguous(at::MemoryFormat::ChannelsLast);
    // NHWC memory: the channel LayerNorm is a last-dim layer_norm on the permuted view.
    const at::Tensor y = at::layer_norm(r.dw(x).permute({0, 2, 3, 1}), {cin}, r.ln_w, r.ln_b, 1e-6);
    at::Tensor z = r.pw2(at::gelu(r.pw1(y.permute({0, 3, 1, 2}))));
    h = r.final(z.mul_(r.gamma4).add_(x));
  }
  return h;
}

NetOutput Network::forward(const at::Tensor& img1, const at::Tensor& img2, int iters,
                           const std::vector<int>& upsample_steps, at::Tensor fmap1,
                           at::Tensor fmap2, Trace* trace) const {
  if (!loaded_) throw std::logic_error("SEA-RAFT: forward() before load()");
  if (iters < 0) throw std::invalid_argument("SEA-RAFT: iters must be >= 0");
  const int64_t dim = cfg_.dim;
  std::set<int> want(upsample_steps.begin(), upsample_steps.end());
  if (want.empty()) want.insert(iters);
  NetOutput out;
  out.flow.resize(static_cast<size_t>(iters) + 1);
  out.info.resize(static_cast<size_t>(iters) + 1);

  Timing& tm = out.timing;
  Lap lap;
  const at::Tensor c = init_conv_(encode(cnet_, at::cat({img1, img2}, 1)));
  at::Tensor net = c.narrow(1, 0, dim).contiguous();
  const at::Tensor context = c.narrow(1, dim, dim).contiguous();
  lap.to(&tm.context);
  auto head = [&](int step, at::Tensor* flow8, at::Tensor* info8) {
    const at::Tensor fh = fh2_(reluInPlace(fh0_(net)));
    if (trace) trace->flow_head.push_back(fh);
    *flow8 = step == 0 ? fh.narrow(1, 0, 2).contiguous() : *flow8 + fh.narrow(1, 0, 2);
    *info8 = fh.narrow(1, 2, 4).contiguous();
    if (trace) trace->flow8.push_back(*flow8);
    lap.to(&tm.heads);
    if (want.count(step)) {
      const at::Tensor mask = up2_(reluInPlace(up0_(net))) * 0.25;
      auto [f, i] = upsample(*flow8, *info8, mask);
      out.flow[static_cast<size_t>(step)] = f;
      out.info[static_cast<size_t>(step)] = i;
      lap.to(&tm.upsample);
    }
  };
  if (trace) trace->init_conv_out = c;
  at::Tensor flow8, info8;
  head(0, &flow8, &info8);
  if (iters == 0) return out;

  // One image at a time: batch 2 runs slower per image in this LibTorch (oneDNN NCHW
  // kernels and layout copies), and the cache wants per-image features anyway.
  if (!fmap1.defined()) fmap1 = features(img1);
  if (!fmap2.defined()) fmap2 = features(img2);
  lap.to(&tm.features);
  if (trace) trace->fmap1 = fmap1, trace->fmap2 = fmap2;
  const std::vector<at::Tensor> pyr = corrPyramid(fmap2);
  const int64_t h = flow8.size(2), w = flow8.size(3);
  const at::Tensor gx = at::arange(w, at::kFloat).view({1, 1, 1, w}).expand({1, 1, h, w});
  const at::Tensor gy = at::arange(h, at::kFloat).view({1, 1, h, 1}).expand({1, 1, h, w});
  const at::Tensor grid = at::cat({gx, gy}, 1);
  lap.to(&tm.pyramid);
  for (int k = 1; k <= iters; ++k) {
    const at::Tensor corr = corrLookup(fmap1, pyr, grid + flow8);
    if (trace) trace->corr.push_back(corr);
    lap.to(&tm.lookup);
    net = update(net, context, corr, flow8);
    if (trace) trace->net.push_back(net);
    lap.to(&tm.update);
    head(k, &flow8, &info8);
  }
  return out;
}

}  // namespace gvio::searaft
