#include "gvio/frontend/frontend.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <map>
#include <set>

#include "gvio/frontend/frontend_draw.hpp"
#include "gvio/frontend/frontend_test_util.hpp"

namespace gvio {
namespace {

std::vector<FrameObservations> runAll(Frontend* fe, const std::vector<StereoFrame>& frames) {
  std::vector<FrameObservations> out;
  for (const StereoFrame& f : frames) out.push_back(fe->process(f));
  return out;
}

TEST(Frontend, StableIdsTrackLengthsAndStereoOnRealFlight) {
  const auto frames = test::inflightFrames();
  Frontend fe(FrontendConfig{}, test::eurocStereo());
  std::map<int64_t, int> prev_len;
  FrontendStats sum;
  for (const StereoFrame& f : frames) {
    const FrameObservations obs = fe.process(f);
    const FrontendStats& st = fe.lastStats();
    sum += st;
    EXPECT_EQ(obs.t, f.t);
    EXPECT_EQ(obs.frame_index, f.index);
    std::set<int64_t> ids;
    std::map<int64_t, int> len;
    int with_right = 0;
    for (const FeatureObservation& o : obs.features) {
      EXPECT_TRUE(ids.insert(o.id).second) << "duplicate id " << o.id;
      len[o.id] = o.track_length;
      if (o.track_length > 1) {
        ASSERT_TRUE(prev_len.count(o.id)) << "id " << o.id << " continues but was not there";
        EXPECT_EQ(o.track_length, prev_len[o.id] + 1);
      } else {
        EXPECT_FALSE(prev_len.count(o.id));
      }
      with_right += o.has_right;
    }
    EXPECT_EQ(st.features, static_cast<int>(obs.features.size()));
    EXPECT_EQ(st.features, st.tracked_left + st.new_features);
    EXPECT_EQ(st.with_right, with_right);
    EXPECT_EQ(st.stereo.checked, st.stereo.accepted + st.stereo.invalid +
                                     st.stereo.rejected_uncertainty +
                                     st.stereo.rejected_epipolar + st.stereo.rejected_depth);
    EXPECT_GT(st.features, 300);
    EXPECT_GT(double(with_right) / st.features, 0.7);
    if (f.index > 0) {
      // KLT survival (pruning drops tracks on purpose).
      EXPECT_GT(double(st.tracked_left + st.pruned) / prev_len.size(), 0.8);
      EXPECT_EQ(st.lost_left + st.tracked_left + st.pruned, static_cast<int>(prev_len.size()));
    }
    std::printf("frame %d: %d features (%d tracked, %d pruned, %d new), %d with right (%d tracked right, "
                "%d lost right, %d temporal rejected), stereo %d/%d accepted (unc %d, epi %d, "
                "depth %d, invalid %d)\n",
                f.index, st.features, st.tracked_left, st.pruned, st.new_features, st.with_right,
                st.tracked_right, st.lost_right, st.rejected_temporal_right, st.stereo.accepted,
                st.stereo.checked, st.stereo.rejected_uncertainty, st.stereo.rejected_epipolar,
                st.stereo.rejected_depth, st.stereo.invalid);
    prev_len = len;
  }
  EXPECT_EQ(fe.totalStats().frames, 10);
  EXPECT_EQ(fe.totalStats().features, sum.features);
  EXPECT_EQ(fe.totalStats().stereo.accepted, sum.stereo.accepted);
  EXPECT_EQ(fe.timers().get("frontend.total").count, 10);
  EXPECT_EQ(fe.timers().get("frontend.detect").count, 10);
  EXPECT_EQ(fe.timers().get("frontend.temporal").count, 9);
}

TEST(Frontend, CovariancesFollowEquation8) {
  const auto frames = test::inflightFrames();
  FrontendConfig cfg;
  cfg.covariance.sigma_obs_px2 = 0.8;
  cfg.covariance.lambda_px2 = 10.0;
  Frontend fe(cfg, test::eurocStereo());
  int dense = 0, temporal = 0;
  for (size_t k = 0; k < 3; ++k) {
    for (const FeatureObservation& o : fe.process(frames[k]).features) {
      EXPECT_TRUE(o.cov_left.isApprox(0.8 * Mat2::Identity()));
      if (!o.has_right) continue;
      if (o.right_source == StereoSource::kDense) {
        ++dense;
        ASSERT_GE(o.uncertainty, 0.0);
        EXPECT_LT(o.uncertainty, cfg.verifier.eps_net);
        const double var = 0.8 + 10.0 * o.uncertainty * o.uncertainty;
        EXPECT_TRUE(o.cov_right.isApprox(var * Mat2::Identity()));
      } else {
        ASSERT_EQ(o.right_source, StereoSource::kTemporal);
        ++temporal;
        EXPECT_TRUE(o.cov_right.isApprox(0.8 * Mat2::Identity()));
        EXPECT_EQ(o.uncertainty, -1.0);
      }
    }
  }
  EXPECT_GT(dense, 300);
  EXPECT_GT(temporal, 300);

  cfg.covariance.weighting = false;
  Frontend off(cfg, test::eurocStereo());
  for (const FeatureObservation& o : off.process(frames[0]).features)
    if (o.has_right) {
      EXPECT_TRUE(o.cov_right.isApprox(0.8 * Mat2::Identity()));
    }
}

TEST(Frontend, AblationSwitches) {
  const auto frames = test::inflightFrames();
  const std::vector<StereoFrame> four(frames.begin(), frames.begin() + 4);
  struct Case {
    std::string temporal, stereo, verify;
    StereoSource source;
  };
  for (const Case& c : {Case{"klt", "klt", "uncertainty+epipolar", StereoSource::kKlt},
                        Case{"klt", "dense", "none", StereoSource::kDense},
                        Case{"klt", "dense", "uncertainty", StereoSource::kDense},
                        Case{"dense", "klt", "uncertainty+epipolar", StereoSource::kKlt}}) {
    FrontendConfig cfg;
    cfg.temporal.tracker = c.temporal;
    cfg.stereo.matcher = c.stereo;
    cfg.verifier.mode = c.verify;
    Frontend fe(cfg, test::eurocStereo());
    const auto out = runAll(&fe, four);
    const FrontendStats& tot = fe.totalStats();
    std::printf("temporal %-5s stereo %-5s verify %-21s: tracked %d, stereo %d/%d, rejected "
                "unc %d epi %d depth %d, temporal right rejected %d\n",
                c.temporal.c_str(), c.stereo.c_str(), c.verify.c_str(), tot.tracked_left,
                tot.stereo.accepted, tot.stereo.checked, tot.stereo.rejected_uncertainty,
                tot.stereo.rejected_epipolar, tot.stereo.rejected_depth,
                tot.rejected_temporal_right);
    EXPECT_GT(tot.tracked_left, 0.8 * (tot.features - tot.new_features) - 1);
    EXPECT_GT(tot.tracked_left, 900);
    EXPECT_GT(tot.stereo.accepted, 0.6 * tot.stereo.checked);
    if (c.verify == "none") {
      EXPECT_EQ(tot.stereo.rejected_uncertainty + tot.stereo.rejected_epipolar +
                    tot.stereo.rejected_depth + tot.rejected_temporal_right,
                0);
    }
    if (c.verify == "uncertainty") {
      EXPECT_EQ(tot.stereo.rejected_epipolar, 0);
    }
    int from_matcher = 0;
    for (const FeatureObservation& o : out[0].features)
      if (o.has_right) {
        EXPECT_EQ(o.right_source, c.source);
        ++from_matcher;
      }
    EXPECT_GT(from_matcher, 200);
  }
  FrontendConfig bad;
  bad.stereo.matcher = "searaft";
  EXPECT_THROW(Frontend(bad, test::eurocStereo()), std::runtime_error);
  bad.stereo.matcher = "klt";
  bad.temporal.tracker = "orb";
  EXPECT_THROW(Frontend(bad, test::eurocStereo()), std::invalid_argument);
}

TEST(Frontend, RightStreamLossDropsOnlyTheRightObservation) {
  const auto frames = test::inflightFrames();
  FrontendConfig cfg;
  cfg.stereo.rematch_lost_right = false;
  Frontend fe(cfg, test::eurocStereo());
  const FrameObservations first = fe.process(frames[0]);
  StereoFrame broken = frames[1];
  cv::Mat noise(broken.right.size(), CV_8UC1);
  cv::randu(noise, 0, 255);
  broken.right = noise;  // the right camera sees garbage for one frame
  const FrameObservations second = fe.process(broken);
  const FrontendStats& st = fe.lastStats();
  std::printf("right garbage: tracked left %d of %zu, tracked right %d, lost right %d\n",
              st.tracked_left, first.features.size(), st.tracked_right, st.lost_right);
  EXPECT_GT(st.tracked_left, 0.8 * first.features.size());
  EXPECT_LT(st.tracked_right, 0.1 * first.features.size());
  int old_with_right = 0;
  for (const FeatureObservation& o : second.features)
    if (o.track_length > 1) old_with_right += o.has_right;
  EXPECT_LT(old_with_right, 0.1 * st.tracked_left);

  // With re-matching on, the next good frame gives the survivors their right observation back.
  FrontendConfig cfg2;
  Frontend fe2(cfg2, test::eurocStereo());
  fe2.process(frames[0]);
  fe2.process(broken);
  const FrameObservations third = fe2.process(frames[2]);
  int old = 0, old_right = 0;
  for (const FeatureObservation& o : third.features)
    if (o.track_length > 2) {
      ++old;
      old_right += o.has_right;
    }
  EXPECT_GT(double(old_right) / old, 0.7);
}

TEST(Frontend, RotationPriorIdentityChangesNothingAndBadImagesThrow) {
  const auto frames = test::inflightFrames();
  Frontend a(FrontendConfig{}, test::eurocStereo()), b(FrontendConfig{}, test::eurocStereo());
  for (size_t k = 0; k < 3; ++k) {
    const auto oa = a.process(frames[k]);
    const auto ob = b.process(frames[k], Mat3::Identity());
    ASSERT_EQ(oa.features.size(), ob.features.size());
    for (size_t i = 0; i < oa.features.size(); ++i)
      EXPECT_NEAR((oa.features[i].uv_left - ob.features[i].uv_left).norm(), 0.0, 1e-3);
  }
  StereoFrame small = frames[0];
  cv::resize(frames[0].left, small.left, cv::Size(376, 240));
  EXPECT_THROW(a.process(small), std::invalid_argument);
  StereoFrame empty = frames[0];
  empty.right = cv::Mat();
  EXPECT_THROW(a.process(empty), std::invalid_argument);
}

TEST(Frontend, BlurredAndDarkenedSequencesStillTrack) {
  const auto frames = test::inflightFrames();
  for (int mode = 0; mode < 2; ++mode) {
    std::vector<StereoFrame> degraded = frames;
    for (StereoFrame& f : degraded) {
      for (cv::Mat* im : {&f.left, &f.right}) {
        cv::Mat d;
        if (mode == 0) cv::GaussianBlur(*im, d, cv::Size(0, 0), 2.0);
        else im->convertTo(d, CV_8UC1, 0.3);
        *im = d;
      }
    }
    Frontend fe(FrontendConfig{}, test::eurocStereo());
    runAll(&fe, degraded);
    const FrontendStats& t = fe.totalStats();
    const double kept = double(t.tracked_left) / (t.features - fe.lastStats().features);
    std::printf("%s: %d features/frame, %.1f%% of features carried to the next frame, "
                "%.1f%% with right\n",
                mode ? "dark" : "blur", t.features / t.frames, 100 * kept,
                100.0 * t.with_right / t.features);
    EXPECT_GT(t.features / t.frames, 200);
    EXPECT_GT(kept, 0.7);
    EXPECT_GT(double(t.with_right) / t.features, 0.6);
  }
}

TEST(Frontend, DrawingsHaveTheExpectedLayout) {
  const auto frames = test::inflightFrames();
  Frontend fe(FrontendConfig{}, test::eurocStereo());
  fe.process(frames[0]);
  const auto obs = fe.process(frames[1]);
  const cv::Mat tracks = drawTracks(frames[1].left, obs, fe.lastDebug());
  const cv::Mat stereo = drawStereo(frames[1].left, frames[1].right, fe.lastDebug());
  EXPECT_EQ(tracks.size(), frames[1].left.size());
  EXPECT_EQ(tracks.type(), CV_8UC3);
  EXPECT_EQ(stereo.cols, 2 * 752);
  EXPECT_EQ(stereo.rows, 2 * 480);
  EXPECT_EQ(fe.lastDebug().prev_uv_left.size(), obs.features.size());
  EXPECT_FALSE(fe.lastDebug().stereo.empty());
}

TEST(FrontendConfig, BindsEveryFieldWithDocs) {
  ConfigSchema schema;
  FrontendConfig cfg;
  bindFrontendConfig(schema, &cfg);
  const auto keys = schema.keys();
  EXPECT_EQ(keys.size(), 45u);  // every field of FrontendConfig
  for (const std::string& k : keys) EXPECT_EQ(k.rfind("frontend.", 0), 0u) << k;
  schema.applyOverride("frontend.detector.cell_px=40");
  schema.applyOverride("frontend.stereo.matcher=klt");
  schema.applyOverride("frontend.verifier.eps_geo=0.01");
  schema.applyOverride("frontend.covariance.weighting=false");
  EXPECT_EQ(cfg.detector.cell_px, 40);
  EXPECT_EQ(cfg.stereo.matcher, "klt");
  EXPECT_DOUBLE_EQ(cfg.verifier.eps_geo, 0.01);
  EXPECT_FALSE(cfg.covariance.weighting);
  EXPECT_THROW(schema.applyOverride("frontend.stereo.matcher=sgbm"), std::exception);
  const std::string yaml = schema.toYaml();
  ConfigSchema again;
  FrontendConfig cfg2;
  bindFrontendConfig(again, &cfg2);
  again.loadYamlText(yaml, "round trip");
  EXPECT_EQ(again.values(), schema.values());
}

}  // namespace
}  // namespace gvio
