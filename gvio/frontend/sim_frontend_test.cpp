// Front-end accuracy against the simulator's exact correspondences (gvio/sim truth.hpp):
// a rendered room, the real EuRoC rig, a medium-speed trajectory at 20 Hz.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <map>
#include <memory>
#include <optional>

#include "gvio/frontend/frontend.hpp"
#include "gvio/frontend/frontend_test_util.hpp"
#include "gvio/sim/renderer.hpp"
#include "gvio/sim/trajectory.hpp"
#include "gvio/sim/truth.hpp"
#include "gvio/sim/world.hpp"

namespace gvio {
namespace {

struct SimSequence {
  RigCalibration rig = eurocRig();
  std::vector<StereoFrame> frames;
  std::vector<cv::Mat> depth_left;
  std::vector<SE3> T_w_c0;
};

// Renders n stereo frames (8-bit, noise-free radiance) with the left depth truth. Built once.
const SimSequence& simSequence() {
  static const SimSequence seq = [] {
    SimSequence s;
    const sim::Aabb box = sim::sceneFlightBox(sim::SceneKind::kRoom, 4);
    const sim::SplineTrajectory traj =
        sim::makeTrajectory(sim::MotionPreset::kMedium, 4, 4.0, box, 1.0);
    std::vector<Vec3> path;
    for (double t = 0; t < 5.0; t += 0.1) path.push_back(traj.pose(t).translation());
    const sim::World world = sim::makeWorld(sim::SceneKind::kRoom, 4, path);
    const sim::Renderer renderer(world, s.rig.stereo, 1);
    for (int k = 0; k < 6; ++k) {
      const double t = 2.0 + 0.05 * k;
      StereoFrame f;
      f.index = k;
      f.t = secToNs(t);
      cv::Mat rad, depth;
      const SE3 T0 = traj.pose(t) * s.rig.stereo.T_b_c(0);
      renderer.renderParallel(0, T0, {}, &rad, &depth, 2);
      rad.convertTo(f.left, CV_8UC1, 255.0);
      renderer.renderParallel(1, traj.pose(t) * s.rig.stereo.T_b_c(1), {}, &rad, nullptr, 2);
      rad.convertTo(f.right, CV_8UC1, 255.0);
      s.frames.push_back(f);
      s.depth_left.push_back(depth);
      s.T_w_c0.push_back(T0);
    }
    return s;
  }();
  return seq;
}

struct Errors {
  std::vector<double> temporal, stereo_new, stereo_tracked;
};

// Runs the front-end and scores every observation against the truth: left positions
// against the true temporal match of the previous frame's position; right positions
// against the true stereo match of the left position.
// With `prior`, the true camera rotation k-1 -> k is handed in as the gyro prior would be.
Errors score(const FrontendConfig& cfg, const std::vector<StereoFrame>& frames, bool prior) {
  const SimSequence& s = simSequence();
  Frontend fe(cfg, s.rig.stereo);
  Errors e;
  std::map<int64_t, Vec2> prev;
  for (size_t k = 0; k < frames.size(); ++k) {
    std::map<int64_t, Vec2> cur;
    std::optional<Mat3> R;
    if (prior && k > 0) R = s.T_w_c0[k].rotation().transpose() * s.T_w_c0[k - 1].rotation();
    for (const FeatureObservation& o : fe.process(frames[k], R).features) {
      cur[o.id] = o.uv_left;
      Vec2 uv;
      if (k > 0 && prev.count(o.id) &&
          sim::trueTemporalMatch(s.depth_left[k - 1], prev[o.id], s.T_w_c0[k - 1], s.T_w_c0[k],
                                 s.rig.stereo.camera(0), &uv, &s.depth_left[k])) {
        e.temporal.push_back((uv - o.uv_left).norm());
      }
      if (o.has_right && sim::trueStereoMatch(s.depth_left[k], o.uv_left, s.rig.stereo, &uv)) {
        const double err = (uv - o.uv_right).norm();
        (o.right_source == StereoSource::kTemporal ? e.stereo_tracked : e.stereo_new)
            .push_back(err);
      }
    }
    prev = cur;
  }
  return e;
}

double fractionBelow(const std::vector<double>& v, double x) {
  int n = 0;
  for (double d : v) n += d < x;
  return v.empty() ? 0.0 : double(n) / v.size();
}

TEST(SimFrontend, TemporalAndStereoErrorsAgainstTruth) {
  const SimSequence& s = simSequence();
  // Without the rotation prior, KLT aliases on the room's checkerboard walls (period ~20 px,
  // motion ~25 px per frame) and the forward-backward check cannot tell: a documented limit.
  const Errors no_prior = score(FrontendConfig{}, s.frames, false);
  std::printf("sim, no rotation prior: temporal median %.3f px, %.1f%% < 1 px (n=%zu)\n",
              test::median(no_prior.temporal), 100 * fractionBelow(no_prior.temporal, 1.0),
              no_prior.temporal.size());
  for (const std::string matcher : {"klt", "dense"}) {
    FrontendConfig cfg;
    cfg.stereo.matcher = matcher;
    const Errors e = score(cfg, s.frames, true);
    std::printf("sim, stereo %-5s: temporal median %.3f px (n=%zu, %.1f%% < 1 px); stereo new "
                "median %.3f px (n=%zu, %.1f%% < 1 px); stereo tracked median %.3f px (n=%zu)\n",
                matcher.c_str(), test::median(e.temporal), e.temporal.size(),
                100 * fractionBelow(e.temporal, 1.0), test::median(e.stereo_new),
                e.stereo_new.size(), 100 * fractionBelow(e.stereo_new, 1.0),
                test::median(e.stereo_tracked), e.stereo_tracked.size());
    ASSERT_GT(e.temporal.size(), 500u);
    EXPECT_LT(test::median(e.temporal), 0.3);  // quality bar on clean data
    EXPECT_GT(fractionBelow(e.temporal, 1.0), 0.9);
    EXPECT_LT(test::median(e.stereo_new), 0.5);
    EXPECT_GT(fractionBelow(e.stereo_new, 2.0), 0.9);
    EXPECT_LT(test::median(e.stereo_tracked), 0.5);
  }
}

TEST(SimFrontend, NoisyBlurredAndDarkSimulatedImagesStillTrack) {
  const SimSequence& s = simSequence();
  for (int mode = 0; mode < 3; ++mode) {
    std::vector<StereoFrame> frames = s.frames;
    cv::RNG rng(5);
    for (StereoFrame& f : frames)
      for (cv::Mat* im : {&f.left, &f.right}) {
        cv::Mat d, noise(im->size(), CV_16SC1);
        if (mode == 0) {
          rng.fill(noise, cv::RNG::NORMAL, 0, 3.0);  // read noise, 3 DN
          cv::Mat n16;
          im->convertTo(n16, CV_16SC1);
          cv::Mat(n16 + noise).convertTo(d, CV_8UC1);
        } else if (mode == 1) {
          cv::GaussianBlur(*im, d, cv::Size(0, 0), 1.5);
        } else {
          im->convertTo(d, CV_8UC1, 0.3);
        }
        *im = d;
      }
    const Errors e = score(FrontendConfig{}, frames, true);
    const char* name[] = {"noise 3 DN", "blur 1.5 px", "dark x0.3"};
    std::printf("sim %-11s: temporal median %.3f px (n=%zu), stereo new median %.3f px (n=%zu)\n",
                name[mode], test::median(e.temporal), e.temporal.size(),
                test::median(e.stereo_new), e.stereo_new.size());
    EXPECT_GT(e.temporal.size(), 300u);
    EXPECT_LT(test::median(e.temporal), 0.5);
    EXPECT_GT(fractionBelow(e.temporal, 1.0), 0.8);
    EXPECT_LT(test::median(e.stereo_new), 1.0);
  }
}

}  // namespace
}  // namespace gvio
