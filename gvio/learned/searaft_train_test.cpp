// The training formulation (TrainNet) against the inference Network and the official
// outputs, its gradients against finite differences, and the loss against a hand computation.
#include "gvio/learned/searaft_train.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "gvio/learned/learned_test_util.hpp"
#include "gvio/learned/npy.hpp"
#include "gvio/learned/safetensors.hpp"
#include "gvio/learned/searaft_model.hpp"

namespace gvio::searaft {
namespace {

using test::maxAbs;
using test::tensorOf;
using test::tinyConfig;
const std::string& kDir = test::kFixtureDir;



at::Tensor fixtureImage(const std::string& name) {  // normalized [1,3,128,160]
  return test::fixtureImage(name) * (2.0 / 255.0) - 1.0;
}

// Eval mode on the fixture's weights: the official outputs of every step and the inference
// Network's, to float tolerance.
TEST(SearaftTrain, EvalModeEqualsTheInferenceNetworkAndTheOfficialOutputs) {
  const SafetensorsFile w = SafetensorsFile::read(kDir + "weights_S_random.safetensors");
  const SafetensorsFile expected =
      SafetensorsFile::read(kDir + "case_a_128x160/expected.safetensors");
  TrainNet tn(modelConfig("S"));
  tn.load(w);
  tn.setTraining(false);
  Network net(modelConfig("S"));
  net.load(w);
  const at::Tensor a = fixtureImage("image1.npy"), b = fixtureImage("image2.npy");
  at::NoGradGuard ng;
  const TrainOutput t = tn.forward(a, b, 4);
  const NetOutput n = net.forward(a, b, 4, {0, 1, 2, 3, 4});
  ASSERT_EQ(t.flow.size(), 5u);
  for (int k = 0; k <= 4; ++k) {
    const std::string s = std::to_string(k);
    const double dn = maxAbs(t.flow[k], n.flow[k]),
                 de = maxAbs(t.flow[k], tensorOf(expected, "flow_" + s));
    EXPECT_LT(dn, 1e-4) << k;
    EXPECT_LT(de, 1e-4) << k;
    EXPECT_LT(maxAbs(t.info[k], n.info[k]), 1e-5) << k;
    EXPECT_LT(maxAbs(t.info[k], tensorOf(expected, "info_" + s)), 1e-5) << k;
    std::printf("step %d: train vs inference %.2e px, vs official %.2e px\n", k, dn, de);
  }
  EXPECT_GT(t.flow[4].abs().max().item<double>(), 0.1);  // not a trivial output
}

// A written state (aliases included) loads into the inference Network and gives the same
// output: here for the XS architecture from a random initialisation.
TEST(SearaftTrain, RandomXsStateRoundTripsThroughSafetensorsIntoNetwork) {
  TrainNet tn(modelConfig("XS"));
  tn.initRandom(7);
  tn.setTraining(false);
  const SafetensorsFile f = SafetensorsFile::parse(writeSafetensors(tn.stateTensors()), "xs");
  EXPECT_TRUE(f.has("fnet.layer2.0.downsample.1.running_var"));
  Network net(modelConfig("XS"));
  net.load(f);
  at::manual_seed(1);
  const at::Tensor a = at::rand({1, 3, 128, 192}) * 2 - 1, b = at::rand({1, 3, 128, 192}) * 2 - 1;
  at::NoGradGuard ng;
  const TrainOutput t = tn.forward(a, b, 2);
  const NetOutput n = net.forward(a, b, 2, {0, 2});
  EXPECT_LT(maxAbs(t.flow[2], n.flow[2]), 1e-4);
  EXPECT_LT(maxAbs(t.info[0], n.info[0]), 1e-5);
  // Different seeds, different weights; the same seed, the same.
  TrainNet t2(modelConfig("XS")), t3(modelConfig("XS"));
  t2.initRandom(7), t3.initRandom(8);
  const at::Tensor& w1 = tn.tensors().at("cnet.conv1.weight");
  EXPECT_TRUE(at::equal(w1, t2.tensors().at("cnet.conv1.weight")));
  EXPECT_FALSE(at::equal(w1, t3.tensors().at("cnet.conv1.weight")));
  // Kaiming-normal fan_out: std sqrt(2 / (32 * 49)) for the 7x7 stem.
  EXPECT_NEAR(w1.std().item<double>(), std::sqrt(2.0 / (32 * 49)), 0.004);
  EXPECT_NEAR(tn.tensors().at("update_block.refine.0.gamma").max().item<double>(), 1e-6, 1e-12);
}


// d loss / d theta along a random direction: autograd vs central differences, in double.
// The official forward detaches the flow fed to each refinement, so a parameter that moves
// flow_8x of step 0 (cnet, init_conv, flow_head, upsample_weight) is checked with 0
// iterations, fnet and the update block with 1 iteration (nothing they move is detached).
double directionalCheck(TrainNet* tn, int iters, const std::vector<std::string>& prefixes) {
  at::manual_seed(11);
  const at::Tensor a = at::rand({2, 3, 32, 40}, at::kDouble) * 2 - 1;
  const at::Tensor b = at::rand({2, 3, 32, 40}, at::kDouble) * 2 - 1;
  const at::Tensor gt = at::randn({2, 2, 32, 40}, at::kDouble) * 2;
  at::Tensor valid = (at::rand({2, 32, 40}, at::kDouble) > 0.2).to(at::kDouble);
  auto loss = [&] {
    const TrainOutput o = tn->forward(a, b, iters);
    // Random info so that both mixture components and the b0 clamp are active.
    return sequenceLoss(o, gt, valid, 0.85, 0.0, 10.0).loss;
  };
  std::map<std::string, at::Tensor> dir;
  for (const std::string& n : tn->learnable())
    for (const std::string& p : prefixes)
      if (n.rfind(p, 0) == 0) dir[n] = at::randn_like(tn->tensors().at(n));
  EXPECT_FALSE(dir.empty());
  at::Tensor l = loss();
  l.backward();
  double analytic = 0;
  for (auto& [n, d] : dir) {
    const at::Tensor& g = tn->tensors().at(n).grad();
    if (g.defined()) analytic += (g * d).sum().item<double>();
  }
  const double eps = 1e-6;
  auto shifted = [&](double s) {
    at::NoGradGuard ng;
    for (auto& [n, d] : dir) tn->tensors().at(n).add_(d * s);
    const double v = loss().item<double>();
    for (auto& [n, d] : dir) tn->tensors().at(n).sub_(d * s);
    return v;
  };
  const double numeric = (shifted(eps) - shifted(-eps)) / (2 * eps);
  std::printf("iters %d: analytic %.9g numeric %.9g\n", iters, analytic, numeric);
  EXPECT_GT(std::abs(analytic), 1e-6);
  return std::abs(analytic - numeric) / std::max(1e-12, std::abs(numeric));
}

TEST(SearaftTrain, GradientMatchesFiniteDifferencesOnATinyConfig) {
  TrainNet tn(tinyConfig());
  tn.initRandom(3);
  // Larger layer scales than the 1e-6 init, so that the ConvNeXt branch matters.
  tn.tensors().at("update_block.refine.0.gamma").detach().fill_(0.5);
  tn.toDtype(at::kDouble);
  tn.setTraining(true);
  EXPECT_LT(directionalCheck(&tn, 0, {"cnet.", "init_conv.", "flow_head.", "upsample_weight."}),
            1e-5);
  EXPECT_LT(directionalCheck(&tn, 1, {"fnet.", "update_block."}), 1e-5);
}

// The loss against the formula evaluated by hand for three pixels and two steps.
TEST(SearaftTrain, LossEqualsTheHandComputedMixtureOfLaplace) {
  // N=1, H=1, W=3. Pixel 0: valid; pixel 1: invalid mask; pixel 2: |gt| >= 400.
  const at::Tensor gt = at::tensor({1.0f, 0.0f, 400.0f, 2.0f, 0.0f, 0.0f}).view({1, 2, 1, 3});
  const at::Tensor valid = at::tensor({1.0f, 0.0f, 1.0f}).view({1, 1, 3});
  TrainOutput o;
  // Step 0: pred (0, 0.5); logits (0, 0); ch2 = 1 -> log b0 = 1; ch3 = 0.7 -> clamped to 0.
  // Step 1: pred (1.5, 2); logits (1, -1); ch2 = 12 -> clamped to 10; ch3 = -3 (kept: var_min -5).
  auto px = [](std::vector<float> v) {
    return at::tensor(v).view({1, -1, 1, 1}).expand({1, -1, 1, 3}).contiguous();
  };
  o.flow = {px({0.0f, 0.5f}), px({1.5f, 2.0f})};
  o.info = {px({0.0f, 0.0f, 1.0f, 0.7f}), px({1.0f, -1.0f, 12.0f, -3.0f})};
  auto nll = [](double e, double w0, double w1, double lb0, double lb1) {
    const double z = std::exp(w0) + std::exp(w1);
    const double p = std::exp(w0) / z * std::exp(-e / std::exp(lb0)) / (2 * std::exp(lb0)) +
                     std::exp(w1) / z * std::exp(-e / std::exp(lb1)) / (2 * std::exp(lb1));
    return -std::log(p);
  };
  // Only pixel 0 counts: gt (1, 2). Mean over its 2 components.
  const double l0 = 0.5 * (nll(1.0, 0, 0, 1, 0) + nll(1.5, 0, 0, 1, 0));
  const double l1 = 0.5 * (nll(0.5, 1, -1, 10, -3) + nll(0.0, 1, -1, 10, -3));
  const LossResult r = sequenceLoss(o, gt, valid, 0.8, -5.0, 10.0);
  EXPECT_NEAR(r.loss.item<double>(), 0.8 * l0 + l1, 1e-5);
  EXPECT_NEAR(r.epe, std::hypot(0.5, 0.0), 1e-6);
  EXPECT_NEAR(r.valid_share, 1.0 / 3.0, 1e-9);
  // var_min 0 (every release): ch3 = -3 is clamped to 0.
  const LossResult r0 = sequenceLoss(o, gt, valid, 0.8, 0.0, 10.0);
  const double l1b = 0.5 * (nll(0.5, 1, -1, 10, 0) + nll(0.0, 1, -1, 10, 0));
  EXPECT_NEAR(r0.loss.item<double>(), 0.8 * l0 + l1b, 1e-5);
}

// The differentiable lookup and upsampling equal the inference kernels.
TEST(SearaftTrain, LookupAndUpsamplingEqualTheInferenceKernels) {
  at::manual_seed(4);
  const ModelConfig c = modelConfig("S");
  TrainNet tn(c);
  Network net(c);
  const int64_t C = 256, h = 16, w = 20;
  const at::Tensor f1 = at::randn({1, C, h, w}), f2 = at::randn({1, C, h, w});
  std::vector<at::Tensor> pyr = net.corrPyramid(f2);
  const at::Tensor gx = at::arange(w, at::kFloat).view({1, 1, 1, w}).expand({1, 1, h, w});
  const at::Tensor gy = at::arange(h, at::kFloat).view({1, 1, h, 1}).expand({1, 1, h, w});
  const at::Tensor coords = at::cat({gx, gy}, 1) + at::randn({1, 2, h, w}) * 6.0;
  EXPECT_LT(maxAbs(tn.corrLookup(f1, pyr, coords), net.corrLookup(f1, pyr, coords)), 5e-5);
  const at::Tensor flow8 = at::randn({1, 2, 5, 7}), info8 = at::randn({1, 4, 5, 7});
  const at::Tensor mask = at::randn({1, 576, 5, 7}) * 3.0;
  const auto [a1, b1] = TrainNet::upsample(flow8, info8, mask);
  const auto [a2, b2] = Network::upsample(flow8, info8, mask);
  EXPECT_LT(maxAbs(a1, a2), 1e-5);
  EXPECT_LT(maxAbs(b1, b2), 1e-6);
}

TEST(SearaftTrain, RejectsSizesThePyramidCannotHold) {
  TrainNet tn(modelConfig("XS"));
  const at::Tensor a = at::zeros({1, 3, 120, 160});
  EXPECT_THROW(tn.forward(a, a, 1), std::invalid_argument);
}

}  // namespace
}  // namespace gvio::searaft
