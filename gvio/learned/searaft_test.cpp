// Parity of gvio's SEA-RAFT with the official implementation on the shared fixture
// (../shared/searaft/fixture/README.md: random S weights, a 128x160 pair, the official
// outputs of every iteration and the 1/8-resolution intermediates), at its tolerances.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstring>
#include <memory>

#include "gvio/learned/learned_test_util.hpp"
#include "gvio/learned/npy.hpp"
#include "gvio/learned/safetensors.hpp"
#include "gvio/learned/searaft_flow.hpp"
#include "gvio/learned/searaft_matcher.hpp"
#include "gvio/learned/searaft_model.hpp"

namespace gvio::searaft {
namespace {

using test::fixtureImage;
using test::maxAbs;
using test::tensorOf;
const std::string& kDir = test::kFixtureDir;



// The fixture's weights, with BatchNorm folded (as gvio runs) or applied after each
// convolution (the official arithmetic, for the parity test).
std::shared_ptr<Network> fixtureNet(bool fold = true) {
  static std::shared_ptr<Network> nets[2];
  std::shared_ptr<Network>& net = nets[fold ? 1 : 0];
  if (!net) {
    net = std::make_shared<Network>(modelConfig("S"));
    net->setFoldBatchNorm(fold);
    net->load(SafetensorsFile::read(kDir + "weights_S_random.safetensors"));
  }
  return net;
}


TEST(SearaftModel, ConfigsMirrorTheOfficialJson) {
  const ModelConfig s = modelConfig("S"), m = modelConfig("m"), l = modelConfig("L");
  EXPECT_EQ(s.blocks[0] + s.blocks[1] + s.blocks[2], 6);
  EXPECT_EQ(m.blocks[0], 3);
  EXPECT_EQ(m.blocks[1], 4);
  EXPECT_EQ(m.blocks[2], 6);
  EXPECT_EQ(l.iters, 12);
  EXPECT_EQ(m.iters, 4);
  EXPECT_THROW(modelConfig("XL"), std::invalid_argument);
  // Parameter counts from SPEC.md section 7 (BatchNorm buffers included, aliases excluded).
  auto count = [](const ModelConfig& c) {
    int64_t n = 0;
    for (const auto& [name, shape] : Network(c).parameterShapes()) {
      int64_t k = 1;
      for (int64_t d : shape) k *= d;
      n += k;
    }
    return n;
  };
  EXPECT_EQ(count(s), 8892450);
  EXPECT_EQ(count(m), 19683646);
}

TEST(SearaftModel, LoadsHubLayoutAndFullStateDict) {
  EXPECT_TRUE(fixtureNet()->loaded());
  // A full state dict carries the downsample.1 aliases too: add them and load again.
  const SafetensorsFile hub = SafetensorsFile::read(kDir + "weights_S_random.safetensors");
  std::vector<StWriteTensor> ts;
  for (const auto& [name, e] : hub.entries()) {
    StWriteTensor t{name, e.dtype, e.shape, {}};
    t.bytes.assign(hub.data(e), hub.data(e) + (e.end - e.begin));
    ts.push_back(t);
  }
  for (const auto& [alias, kept] : hub.metadata()) {
    if (alias == "format") continue;
    const StEntry& e = hub.entry(kept);
    StWriteTensor t{alias, e.dtype, e.shape, {}};
    t.bytes.assign(hub.data(e), hub.data(e) + (e.end - e.begin));
    ts.push_back(t);
  }
  EXPECT_EQ(ts.size(), 276u);
  Network full(modelConfig("S"));
  EXPECT_NO_THROW(full.load(SafetensorsFile::parse(writeSafetensors(ts), "full")));
}

TEST(SearaftModel, MismatchedWeightsGiveOneErrorListingThem) {
  const SafetensorsFile hub = SafetensorsFile::read(kDir + "weights_S_random.safetensors");
  std::vector<StWriteTensor> ts;
  for (const auto& [name, e] : hub.entries()) {
    if (name == "flow_head.2.bias") continue;  // missing
    StWriteTensor t{name, e.dtype, e.shape, {}};
    t.bytes.assign(hub.data(e), hub.data(e) + (e.end - e.begin));
    if (name == "init_conv.bias") {  // mis-shaped
      t.shape = {128};
      t.bytes.resize(128 * 4);
    }
    ts.push_back(t);
  }
  ts.push_back({"extra.weight", StDtype::kF32, {1}, std::vector<uint8_t>(4, 0)});
  Network net(modelConfig("S"));
  try {
    net.load(SafetensorsFile::parse(writeSafetensors(ts), "broken.safetensors"));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("broken.safetensors"), std::string::npos) << m;
    EXPECT_NE(m.find("1 missing: flow_head.2.bias"), std::string::npos) << m;
    EXPECT_NE(m.find("1 unexpected: extra.weight"), std::string::npos) << m;
    EXPECT_NE(m.find("init_conv.bias (file [128], model [256])"), std::string::npos) << m;
  }
  EXPECT_FALSE(net.loaded());
  // The S fixture is not an M checkpoint.
  Network m(modelConfig("M"));
  EXPECT_THROW(m.load(hub), std::runtime_error);
}

TEST(SearaftModel, MissingWeightsFileSaysWhatToDo) {
  try {
    FlowEngine e("/nonexistent/Tartan480x640-S.safetensors", "S", FlowOptions{});
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("/nonexistent/Tartan480x640-S.safetensors"), std::string::npos);
    EXPECT_NE(m.find("MemorySlices"), std::string::npos);
    EXPECT_NE(m.find("docs/learned.md"), std::string::npos);
  }
}

// The lookup without an all-pairs volume equals the official one (all-pairs correlation,
// then grid_sample with align_corners=True and zero padding), channel order included.
TEST(SearaftModel, OnDemandCorrelationEqualsAllPairsLookup) {
  at::manual_seed(3);
  const Network& net = *fixtureNet();
  const int64_t C = 256, h = 16, w = 20;
  const at::Tensor f1 = at::randn({1, C, h, w}), f2 = at::randn({1, C, h, w});
  const at::Tensor flow = at::randn({1, 2, h, w}) * 6.0;  // some samples leave the map
  const at::Tensor gx = at::arange(w, at::kFloat).view({1, 1, 1, w}).expand({1, 1, h, w});
  const at::Tensor gy = at::arange(h, at::kFloat).view({1, 1, h, 1}).expand({1, 1, h, w});
  const at::Tensor coords = at::cat({gx, gy}, 1) + flow;
  const std::vector<at::Tensor> pyr = net.corrPyramid(f2);
  const at::Tensor fast = net.corrLookup(f1, pyr, coords);
  // Reference, written the official way.
  const int r = 4;
  std::vector<at::Tensor> levels;
  const at::Tensor d = at::linspace(-r, r, 2 * r + 1);
  const std::vector<at::Tensor> mg = at::meshgrid({d, d}, "ij");
  const at::Tensor delta = at::stack({mg[0], mg[1]}, -1).view({1, 2 * r + 1, 2 * r + 1, 2});
  const at::Tensor a = f1.view({C, h * w}).t();
  for (size_t l = 0; l < pyr.size(); ++l) {
    const int64_t hl = pyr[l].size(2), wl = pyr[l].size(3);
    const at::Tensor corr =
        at::matmul(a, pyr[l].view({C, hl * wl})).view({h * w, 1, hl, wl}) / std::sqrt(double(C));
    const at::Tensor cen = coords.permute({0, 2, 3, 1}).reshape({h * w, 1, 1, 2}) / double(1 << l);
    const at::Tensor pts = cen + delta;  // [hw, 9, 9, 2], first component added to x
    const at::Tensor gxn = 2 * pts.select(-1, 0) / double(wl - 1) - 1;
    const at::Tensor gyn = 2 * pts.select(-1, 1) / double(hl - 1) - 1;
    const at::Tensor s = at::grid_sampler(corr, at::stack({gxn, gyn}, -1), 0, 0, true);
    levels.push_back(s.view({h, w, -1}));
  }
  const at::Tensor ref = at::cat(levels, -1).permute({2, 0, 1}).unsqueeze(0);
  EXPECT_LT(maxAbs(fast, ref), 5e-5);  // values ~N(0,1): dot of 256 unit normals / 16
  EXPECT_GT(ref.abs().max().item<double>(), 2.0);
  // Some windows leave the map (zero padding) and the order is not transposed.
  EXPECT_GT((ref == 0).sum().item<int64_t>(), 0);
  const at::Tensor transposed =
      ref.view({1, 4, 9, 9, h, w}).transpose(2, 3).reshape({1, 324, h, w});
  EXPECT_GT(maxAbs(fast, transposed), 0.5);
}

// The one-pass convex upsampling equals the official unfold / softmax / sum / permute.
TEST(SearaftModel, ConvexUpsamplingEqualsTheOfficialFormula) {
  at::manual_seed(5);
  const int64_t h = 5, w = 7;
  const at::Tensor flow8 = at::randn({1, 2, h, w}), info8 = at::randn({1, 4, h, w});
  const at::Tensor mask = at::randn({1, 576, h, w}) * 3.0;
  const auto [uf, ui] = Network::upsample(flow8, info8, mask);
  const at::Tensor m = at::softmax(mask.view({1, 1, 9, 8, 8, h, w}), 2);
  auto ref = [&](const at::Tensor& x) {
    const int64_t c = x.size(1);
    const at::Tensor u = at::im2col(x, {3, 3}, {1, 1}, {1, 1}, {1, 1}).view({1, c, 9, 1, 1, h, w});
    return at::sum(m * u, 2).permute({0, 1, 4, 2, 5, 3}).reshape({1, c, 8 * h, 8 * w});
  };
  EXPECT_LT(maxAbs(uf, ref(flow8 * 8)), 1e-5);
  EXPECT_LT(maxAbs(ui, ref(info8)), 1e-6);
}

// The official arithmetic (BatchNorm after each convolution) at the fixture README's
// tolerances, and gvio's folded network beside it: folding only re-rounds, but its info
// channels drift further on some CPUs (2.03e-6 on this AVX2 machine at step 0, where the
// unfolded network has 1.43e-6; under 2e-6 on an AVX-512 one), so that run allows 5e-6 there.
class SearaftOfficialParity : public ::testing::TestWithParam<bool> {};

TEST_P(SearaftOfficialParity, MatchesTheOfficialImplementationOnCaseA) {
  const bool fold = GetParam();
  const double info_tol = fold ? 5e-6 : 2e-6;
  const SafetensorsFile expected = SafetensorsFile::read(kDir + "case_a_128x160/expected.safetensors");
  const SafetensorsFile inter = SafetensorsFile::read(kDir + "case_a_128x160/intermediates.safetensors");
  FlowEngine engine(fixtureNet(fold), FlowOptions{});
  Trace tr;
  const NetOutput o = engine.forwardTensors(fixtureImage("image1.npy"), fixtureImage("image2.npy"), 4, &tr);
  ASSERT_EQ(o.flow.size(), 5u);
  // Intermediates first (the debug order of the fixture README).
  std::printf("init_conv_out %.2e fmap1 %.2e flow_head_0 %.2e\n",
              maxAbs(tr.init_conv_out, tensorOf(inter, "init_conv_out")),
              maxAbs(tr.fmap1, tensorOf(inter, "fmap1")),
              maxAbs(tr.flow_head[0], tensorOf(inter, "flow_head_0")));
  EXPECT_LT(maxAbs(tr.init_conv_out, tensorOf(inter, "init_conv_out")), 5e-5);
  EXPECT_LT(maxAbs(tr.fmap1, tensorOf(inter, "fmap1")), 5e-5);
  EXPECT_LT(maxAbs(tr.fmap2, tensorOf(inter, "fmap2")), 5e-5);
  ASSERT_EQ(tr.corr.size(), 4u);
  EXPECT_LT(maxAbs(tr.corr[0], tensorOf(inter, "corr_1")), 5e-3);
  EXPECT_LT(maxAbs(tr.corr[3], tensorOf(inter, "corr_4")), 5e-3);
  for (int k = 0; k <= 4; ++k) {
    const std::string s = std::to_string(k);
    EXPECT_LT(maxAbs(tr.flow_head[k], tensorOf(inter, "flow_head_" + s)), 2e-5) << k;
    EXPECT_LT(maxAbs(tr.flow8[k], tensorOf(inter, "flow8_" + s)), 2e-5) << k;
    if (k > 0) {
      EXPECT_LT(maxAbs(tr.net[k - 1], tensorOf(inter, "net_" + s)), 5e-5) << k;
    }
    const double df = maxAbs(o.flow[k], tensorOf(expected, "flow_" + s));
    const double di = maxAbs(o.info[k], tensorOf(expected, "info_" + s));
    EXPECT_LT(df, 5e-5) << "flow_" << k;
    EXPECT_LT(di, info_tol) << "info_" << k;
    std::printf("step %d: max |d flow| %.2e px, max |d info| %.2e\n", k, df, di);
  }
  // The heatmap (eq. 5 sigma) from the final info.
  const at::Tensor info = o.info[4][0].permute({1, 2, 0}).contiguous();
  cv::Mat info_mat(128, 160, CV_32FC4, info.data_ptr<float>());
  cv::Mat sigma, sigma_hat, var;
  uncertaintyFromInfo(info_mat, modelConfig("S"), 1e-6, 1.0, &sigma, &sigma_hat, &var);
  const at::Tensor heat = tensorOf(expected, "final_heatmap")[0][0].contiguous();
  const cv::Mat heat_mat(128, 160, CV_32FC1, heat.data_ptr<float>());
  EXPECT_LT(cv::norm(sigma, heat_mat, cv::NORM_INF), 2e-6);
  double mn, mx;
  cv::minMaxLoc(sigma_hat, &mn, &mx);
  EXPECT_NEAR(mn, 0.0, 1e-6);
  EXPECT_NEAR(mx, 1.0, 1e-4);
  cv::minMaxLoc(var, &mn, &mx);
  EXPECT_GE(mn, 2.0 - 1e-4);  // b1 is fixed at 1 px: never below 2 px^2
}

// The image path (PNG, BGR->RGB, feature cache) gives the same final flow as the tensor path.
INSTANTIATE_TEST_SUITE_P(BatchNorm, SearaftOfficialParity, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Folded" : "Official"; });

TEST(SearaftParity, ImagePathAndFeatureCacheAgree) {
  const SafetensorsFile expected = SafetensorsFile::read(kDir + "case_a_128x160/expected.safetensors");
  const cv::Mat a = cv::imread(kDir + "case_a_128x160/image1.png", cv::IMREAD_COLOR);
  const cv::Mat b = cv::imread(kDir + "case_a_128x160/image2.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(a.empty());
  FlowOptions opt;
  opt.iters = 4;
  FlowEngine engine(fixtureNet(), opt);
  const FlowResult r1 = engine.compute(a, b);
  const FlowResult r2 = engine.compute(a, b);  // both images' features from the cache
  EXPECT_EQ(engine.cacheHits(), 2);
  const at::Tensor ef = tensorOf(expected, "flow_4")[0].permute({1, 2, 0}).contiguous();
  const cv::Mat ef_mat(128, 160, CV_32FC2, ef.data_ptr<float>());
  EXPECT_LT(cv::norm(r1.flow, ef_mat, cv::NORM_INF), 5e-5);
  EXPECT_EQ(cv::norm(r1.flow, r2.flow, cv::NORM_INF), 0.0);
  opt.feature_cache = 0;
  FlowEngine nocache(fixtureNet(), opt);
  EXPECT_LT(cv::norm(nocache.compute(a, b).flow, r1.flow, cv::NORM_INF), 1e-5);
}

TEST(SearaftFlow, PadsSmallAndOddImagesAndCropsBack) {
  FlowOptions opt;
  opt.iters = 1;
  FlowEngine engine(fixtureNet(), opt);
  cv::Mat a(37, 61, CV_8UC1), b(37, 61, CV_8UC1);
  cv::randu(a, 0, 255);
  cv::randu(b, 0, 255);
  const FlowResult r = engine.compute(a, b);  // padded to 128x128 internally
  EXPECT_EQ(r.flow.size(), a.size());
  EXPECT_EQ(r.flow.type(), CV_32FC2);
  EXPECT_EQ(r.info.type(), CV_32FC4);
  EXPECT_EQ(r.sigma_hat.size(), a.size());
  EXPECT_TRUE(cv::checkRange(r.flow));
  EXPECT_THROW(engine.compute(a, cv::Mat(36, 61, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
}

TEST(SearaftFlow, HalfScaleRescalesTheFlow) {
  // The half-scale run is the full network on images downsampled by 2: its output, resized
  // back, must be 0.5x... no: the flow is multiplied by 2 (= 2^-scale) to full-res pixels.
  FlowOptions opt;
  opt.iters = 2;
  opt.scale = -1;
  FlowEngine half(fixtureNet(), opt);
  const cv::Mat a = cv::imread(kDir + "case_a_128x160/image1.png", cv::IMREAD_COLOR);
  const cv::Mat b = cv::imread(kDir + "case_a_128x160/image2.png", cv::IMREAD_COLOR);
  const FlowResult r = half.compute(a, b);
  ASSERT_EQ(r.flow.size(), a.size());
  // Reference: run full resolution on the pre-downsampled pair and upsample by hand.
  opt.scale = 0;
  FlowEngine full(fixtureNet(), opt);
  const at::Tensor ta = at::upsample_bilinear2d(imageToTensor(a), {64, 80}, false, 0.5, 0.5);
  const at::Tensor tb = at::upsample_bilinear2d(imageToTensor(b), {64, 80}, false, 0.5, 0.5);
  const NetOutput o = full.forwardTensors(ta, tb, 2);
  const at::Tensor up = at::upsample_bilinear2d(o.flow[2], {128, 160}, false, 2.0, 2.0) * 2.0;
  const at::Tensor hwc = up[0].permute({1, 2, 0}).contiguous();
  const cv::Mat ref(128, 160, CV_32FC2, hwc.data_ptr<float>());
  EXPECT_LT(cv::norm(r.flow, ref, cv::NORM_INF), 1e-4);
}

}  // namespace
}  // namespace gvio::searaft
