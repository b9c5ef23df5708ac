// SEA-RAFT inside the front-end (S-RAFT stereo, T-RAFT temporal) on the real EuRoC in-flight
// fixture. The fixture's weights are random, so the network's proposals are mostly wrong: the
// point here is the paper's contract that geometry checks everything the network proposes.
#include <gtest/gtest.h>

#include "gvio/frontend/frontend.hpp"
#include "gvio/frontend/frontend_test_util.hpp"
#include "gvio/frontend/stereo_verifier.hpp"
#include "gvio/learned/searaft_matcher.hpp"

namespace gvio {
namespace {

SearaftConfig fixtureConfig() {
  SearaftConfig c;
  c.weights = std::string(GVIO_SHARED_DIR) + "/searaft/fixture/weights_S_random.safetensors";
  c.scale = -1;  // half resolution keeps the test fast
  c.iters = 1;
  return c;
}

struct Outcome {
  int learned_attempts = 0, learned_accepted = 0, learned_in_output = 0;
  bool all_outputs_verified = true;
};

Outcome runFrames(FrontendConfig fc, int frames, std::shared_ptr<searaft::FlowEngine> engine) {
  const auto data = test::inflightFrames();
  const StereoCalibration& calib = test::eurocStereo();
  auto matcher = std::make_unique<DenseStereoMatcher>(std::make_unique<SearaftDenseFlow>(engine),
                                                      "searaft", StereoSource::kLearned);
  std::unique_ptr<DenseFlow> temporal;
  if (fc.temporal.tracker == "searaft") temporal = std::make_unique<SearaftDenseFlow>(engine);
  Frontend fe(fc, calib, std::move(matcher), std::move(temporal));
  VerifierConfig vc = fc.verifier;
  vc.mode = "uncertainty+epipolar";
  const StereoVerifier check(vc, calib);
  Outcome o;
  for (int i = 0; i < frames; ++i) {
    const FrameObservations obs = fe.process(data[static_cast<size_t>(i)]);
    for (const StereoAttempt& a : fe.lastDebug().stereo) {
      if (a.temporal) continue;
      ++o.learned_attempts;
      if (a.verdict == MatchVerdict::kAccepted) ++o.learned_accepted;
    }
    for (const FeatureObservation& f : obs.features) {
      if (!f.has_right || f.right_source != StereoSource::kLearned) continue;
      ++o.learned_in_output;
      if (check.verify(f.uv_left, f.uv_right, f.uncertainty) != MatchVerdict::kAccepted)
        o.all_outputs_verified = false;
    }
  }
  return o;
}

TEST(SearaftFrontend, GeometryChecksEveryLearnedProposal) {
  auto engine = makeSearaftEngine(fixtureConfig());
  FrontendConfig fc;
  fc.stereo.matcher = "searaft";
  const Outcome verified = runFrames(fc, 3, engine);
  fc.verifier.mode = "none";
  const Outcome raw = runFrames(fc, 3, engine);
  std::printf("random-weight SEA-RAFT proposals: %d attempts, %d accepted with uncertainty+epipolar, "
              "%d of %d accepted unverified\n",
              verified.learned_attempts, verified.learned_accepted, raw.learned_accepted,
              raw.learned_attempts);
  EXPECT_GT(verified.learned_attempts, 100);
  // Every learned right observation that leaves the front-end passes the checks...
  EXPECT_TRUE(verified.all_outputs_verified);
  // ... which reject most proposals of a network that knows nothing; without them the raw
  // proposals go through.
  EXPECT_LT(verified.learned_accepted, verified.learned_attempts / 2);
  EXPECT_GT(raw.learned_accepted, verified.learned_accepted);
  EXPECT_FALSE(raw.all_outputs_verified);
}

TEST(SearaftFrontend, TemporalAndStereoShareOneEngineAndItsFeatureCache) {
  auto engine = makeSearaftEngine(fixtureConfig());
  FrontendConfig fc;
  fc.stereo.matcher = "searaft";
  fc.temporal.tracker = "searaft";
  runFrames(fc, 3, engine);
  // Per frame k >= 1: temporal left (L_{k-1} cached), stereo (L_k from the temporal pass),
  // temporal right (R_{k-1} from the previous stereo pass).
  EXPECT_GE(engine->cacheHits(), 4);
}

TEST(SearaftFrontend, FactoriesReportMissingWeightsAndDevices) {
  SearaftConfig c = fixtureConfig();
  c.weights = "/nonexistent/S.safetensors";
  const SearaftFactories f = searaftFactories(c);
  try {
    f.stereo(FrontendConfig{}, test::eurocStereo());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/S.safetensors"), std::string::npos);
  }
  c = fixtureConfig();
  c.device = "cuda";
  EXPECT_THROW(makeSearaftEngine(c), std::runtime_error);
  // Without a factory the front-end says what is missing.
  FrontendConfig fc;
  fc.temporal.tracker = "searaft";
  EXPECT_THROW(Frontend(fc, test::eurocStereo()), std::runtime_error);
}

}  // namespace
}  // namespace gvio
