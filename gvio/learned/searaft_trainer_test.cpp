// The trainer: the official schedule's values, one AdamW step by hand, and that a resumed run
// continues exactly (same weights, bit for bit, as an uninterrupted one).
#include "gvio/learned/searaft_trainer.hpp"

#include "gvio/learned/learned_test_util.hpp"
#include "gvio/learned/searaft_flow.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace gvio::searaft {
namespace {

namespace fs = std::filesystem;


StereoSample syntheticBatch(int seed) {
  at::manual_seed(seed);
  StereoSample b;
  b.img1 = at::rand({2, 3, 32, 40}) * 255;
  b.img2 = at::rand({2, 3, 32, 40}) * 255;
  b.flow = at::randn({2, 2, 32, 40}) * 3;
  b.valid = at::ones({2, 32, 40});
  return b;
}

TEST(SearaftTrainer, OneCycleScheduleMatchesTorch) {
  // OneCycleLR(max 4e-4, total 1100, pct 0.05, linear): starts at max/25, peaks at step
  // 0.05*1100-1 = 54, ends at max/25/1e4 on step 1099.
  EXPECT_NEAR(oneCycleLr(4e-4, 1100, 0.05, 0), 1.6e-5, 1e-12);
  EXPECT_NEAR(oneCycleLr(4e-4, 1100, 0.05, 54), 4e-4, 1e-12);
  EXPECT_NEAR(oneCycleLr(4e-4, 1100, 0.05, 27), 1.6e-5 + (4e-4 - 1.6e-5) * 27 / 54.0, 1e-12);
  EXPECT_NEAR(oneCycleLr(4e-4, 1100, 0.05, 1099), 1.6e-9, 1e-15);
  EXPECT_NEAR(oneCycleLr(4e-4, 1100, 0.05, 577), 4e-4 + (1.6e-9 - 4e-4) * 523 / 1045.0, 1e-12);
}

TEST(SearaftTrainer, FirstAdamWStepMovesEachWeightByTheRate) {
  // Step 1 of Adam: m / (sqrt(v) + eps) = sign(g) (bias-corrected), so every weight with a
  // gradient moves by lr (after the decoupled decay p *= 1 - lr * wd).
  TrainOptions o;
  o.model = "tiny";
  o.net_iters = 1;
  o.steps = 100;
  Trainer tr(o, test::tinyConfig());
  const at::Tensor before = tr.net().tensors().at("fnet.conv1.weight").detach().clone();
  const StepStats st = tr.train(syntheticBatch(1));
  EXPECT_FALSE(st.skipped);
  EXPECT_GT(st.grad_norm, 0.0);
  EXPECT_NEAR(st.lr, 4e-4 / 25, 1e-12);
  const at::Tensor after = tr.net().tensors().at("fnet.conv1.weight").detach();
  const at::Tensor step = (after - before * (1 - st.lr * o.wdecay)).abs();
  // (float32 rounding of ~0.1 weights: ~1e-8; a gradient near eps = 1e-8 moves less.)
  EXPECT_NEAR(step.max().item<double>(), st.lr, 0.01 * st.lr);
  EXPECT_GT(step.median().item<double>(), 0.99 * st.lr);
  EXPECT_EQ(tr.step(), 1);
}

TEST(SearaftTrainer, ResumeContinuesExactly) {
  TrainOptions o;
  o.model = "tiny";
  o.net_iters = 1;
  o.steps = 10;
  const fs::path ck = fs::temp_directory_path() / ("gvio_trainer_ck_" + std::to_string(::getpid()));
  Trainer a(o, test::tinyConfig());
  a.train(syntheticBatch(1));
  a.saveCheckpoint(ck.string());
  a.train(syntheticBatch(2));
  a.train(syntheticBatch(3));
  TrainOptions o2 = o;
  o2.seed = 99;  // a different initialisation: the checkpoint must replace all of it
  Trainer b(o2, test::tinyConfig());
  b.loadCheckpoint(ck.string());
  EXPECT_EQ(b.step(), 1);
  b.train(syntheticBatch(2));
  b.train(syntheticBatch(3));
  for (const std::string& n : a.net().learnable())
    ASSERT_TRUE(at::equal(a.net().tensors().at(n), b.net().tensors().at(n))) << n;
  EXPECT_TRUE(at::equal(a.net().tensors().at("cnet.bn1.running_mean"),
                        b.net().tensors().at("cnet.bn1.running_mean")));
  // A checkpoint of another model is refused.
  TrainOptions o3 = o;
  o3.model = "other";
  Trainer c(o3, test::tinyConfig());
  EXPECT_THROW(c.loadCheckpoint(ck.string()), std::runtime_error);
  fs::remove(ck);
}

// Weights written by the trainer carry their architecture: model "auto" picks it up, an
// official file (no gvio_model) is S, and a named model wins.
TEST(SearaftTrainer, WeightsNameTheirModelForAutoLoading) {
  TrainOptions o;
  o.model = "XS";
  Trainer tr(o);
  const fs::path w = fs::temp_directory_path() / ("gvio_trainer_w_" + std::to_string(::getpid()));
  tr.saveWeights(w.string());
  const SafetensorsFile f = SafetensorsFile::read(w.string());
  EXPECT_EQ(modelOfWeights(f, "auto"), "XS");
  EXPECT_EQ(modelOfWeights(f, ""), "XS");
  EXPECT_EQ(modelOfWeights(f, "S"), "S");
  const SafetensorsFile official = SafetensorsFile::read(std::string(GVIO_SHARED_DIR) +
                                                         "/searaft/fixture/weights_S_random.safetensors");
  EXPECT_EQ(modelOfWeights(official, "auto"), "S");
  FlowEngine e(w.string(), "auto", FlowOptions{});
  EXPECT_EQ(e.network().config().name, "XS");
  EXPECT_THROW(FlowEngine(w.string(), "S", FlowOptions{}), std::runtime_error);  // shapes differ
  fs::remove(w);
}

}  // namespace
}  // namespace gvio::searaft
