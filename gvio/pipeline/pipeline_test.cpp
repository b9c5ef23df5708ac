// End-to-end tests of the pipeline on simulated sequences with known truth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "gvio/eval/ate.hpp"
#include "gvio/io/euroc_reader.hpp"
#include "gvio/mapping/gaussian_ply.hpp"
#include "gvio/pipeline/report.hpp"
#include "gvio/pipeline/runner.hpp"
#include "gvio/sim/simulator.hpp"
#include "gvio/sim/world.hpp"
#include "gvio_testing/pose_nees.hpp"
#include "gvio_testing/sim_sequence.hpp"

namespace gvio {
namespace {
namespace fs = std::filesystem;

using gvio::test_support::chi2Quantile;
using gvio::test_support::ensureSequence;
using gvio::test_support::Nees;
using gvio::test_support::neesOf;

// Tests bound the solver by iterations only, so results do not depend on machine load.
SystemConfig testConfig() {
  SystemConfig cfg;
  cfg.pipeline.progress = false;
  cfg.backend.max_solver_time_s = 1e3;
  return cfg;
}

RunResult runOn(const std::string& dataset, const SystemConfig& cfg,
                const std::atomic<bool>* stop = nullptr) {
  EurocReader reader(dataset);
  Runner runner(cfg, reader.calibration());
  return runner.run(reader, stop);
}

AteResult ateOf(const std::string& dataset, const RunResult& r) {
  EurocReader reader(dataset);
  return evaluateAte(readTrajectory(*reader.groundTruthPath()), r.trajectory);
}

// A reader that forwards everything to an EurocReader; tests override next().
class ForwardingReader : public DatasetReader {
 public:
  explicit ForwardingReader(const std::string& ds) : inner_(ds) {}
  bool next(DatasetEvent* e) override { return inner_.next(e); }
  const RigCalibration& calibration() const override { return inner_.calibration(); }
  size_t numFrames() const override { return inner_.numFrames(); }
  std::optional<std::string> groundTruthPath() const override { return inner_.groundTruthPath(); }
  std::vector<std::string> warnings() const override { return inner_.warnings(); }
  std::string name() const override { return inner_.name(); }

 protected:
  EurocReader inner_;
};

TEST(Pipeline, CleanRoomSequenceIsAccurate) {
  sim::SimOptions o;
  o.seed = 11;
  o.duration_s = 20.0;
  const std::string ds = ensureSequence("room_clean_20s_seed11", o);
  const RunResult r = runOn(ds, testConfig());
  ASSERT_TRUE(r.success) << r.frames_with_pose << "/" << r.frames_total;
  EXPECT_EQ(r.failures, 0);
  EXPECT_EQ(r.frames_processed, 401u);
  const AteResult ate = ateOf(ds, r);
  std::printf("clean room 20 s: ATE %.4f m over %zu poses, init %s at %.2f s\n", ate.trans_m.rmse,
              ate.matched, r.init_method.c_str(), r.init_time_s);
  EXPECT_LT(ate.trans_m.rmse, 0.05);
  EXPECT_EQ(r.init_method, "standstill");
  EXPECT_LT(r.init_time_s, 1.0);

  // trajectory_cov: one covariance per pose, consistent with the errors (issue #17).
  ASSERT_EQ(r.trajectory_cov.size(), r.trajectory.size());
  const Nees n = neesOf(ds, r, 20);  // one sample a second
  const double k = static_cast<double>(n.samples);
  std::printf(
      "pose NEES over %zu samples: 6-dof %.2f (95%% band [%.2f, %.2f]), position %.2f "
      "([%.2f, %.2f]), rotation %.2f\n",
      n.samples, n.full, chi2Quantile(6 * k, -1.959964) / k, chi2Quantile(6 * k, 1.959964) / k,
      n.position, chi2Quantile(3 * k, -1.959964) / k, chi2Quantile(3 * k, 1.959964) / k,
      n.rotation);
  EXPECT_GT(n.position, chi2Quantile(3 * k, -1.959964) / k);
  EXPECT_LT(n.position, chi2Quantile(3 * k, 1.959964) / k);
  // Measured 6-dof 4.80 in [4.54, 7.65], position 3.19 in [2.00, 4.20]; the rotation part
  // (0.76 for 3) is conservative: the initial roll/pitch prior (1.15 deg) exceeds the
  // standstill initialization's actual tilt error.
  EXPECT_GT(n.full, chi2Quantile(6 * k, -1.959964) / k);
  EXPECT_LT(n.full, chi2Quantile(6 * k, 1.959964) / k);

  // The per-frame record (frames.csv, the report's plots) agrees with the totals.
  ASSERT_EQ(r.frame_log.size(), r.frames_processed);
  size_t posed = 0, first = 0, restarts = 0;
  long features = 0, accepted = 0;
  for (const FrameRecord& f : r.frame_log) {
    posed += f.has_pose;
    first += f.first_pose;
    restarts += f.restart;
    features += f.frontend.features;
    accepted += f.frontend.stereo.accepted;
    EXPECT_GE(f.backend_ms, 0.0);
  }
  EXPECT_EQ(posed, r.frames_with_pose);
  EXPECT_EQ(first, 1u);
  EXPECT_EQ(restarts, size_t(r.failures));
  EXPECT_EQ(features, r.frontend.features);
  EXPECT_EQ(accepted, r.frontend.stereo.accepted);
  EXPECT_NEAR(nsToSec(r.frame_log.front().t) + r.init_time_s,
              nsToSec(std::find_if(r.frame_log.begin(), r.frame_log.end(),
                                   [](const FrameRecord& f) { return f.first_pose; })
                          ->t),
              1e-6);
  // The sparse map: aligned into the truth's frame, the landmarks lie inside the simulated
  // room (its walls, floor and ceiling bound the geometry; 0.3 m slack). A wrong frame, a
  // wrong segment transform or a wrong depth convention puts most of them outside. Measured:
  // 1011 landmarks (seen by >= 6 frames), 89.9% inside; the others lie a median 2.7 m beyond
  // the walls of this 19.6 m hall (far points; docs/report.md).
  const sim::Aabb room = sim::makeWorld(sim::SceneKind::kRoom, o.seed).extent;
  ASSERT_GT(r.landmarks.size(), 500u);
  size_t inside = 0;
  for (const auto& [id, p] : r.landmarks) inside += room.contains(ate.T_gt_est.apply(p), -0.3);
  std::printf("clean room 20 s: %zu landmarks, %.1f%% inside the room\n", r.landmarks.size(),
              100.0 * inside / r.landmarks.size());
  EXPECT_GT(double(inside), 0.85 * r.landmarks.size());
}

// Bit-identical: every stamp and every double of every pose.
bool sameBits(const std::vector<StampedPose>& a, const std::vector<StampedPose>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const SE3& x = a[i].T_w_b;
    const SE3& y = b[i].T_w_b;
    if (a[i].t != b[i].t ||
        std::memcmp(x.translation().data(), y.translation().data(), 3 * sizeof(double)) ||
        std::memcmp(x.so3().coeffs().data(), y.so3().coeffs().data(), 4 * sizeof(double)))
      return false;
  }
  return true;
}

double maxPositionDiff(const RunResult& a, const RunResult& b) {
  double d = 0;
  for (size_t i = 0; i < std::min(a.trajectory.size(), b.trajectory.size()); ++i)
    d = std::max(
        d, (a.trajectory[i].T_w_b.translation() - b.trajectory[i].T_w_b.translation()).norm());
  return d;
}

// Determinism (docs/pipeline.md): the sequential run without read-ahead repeats bit for bit,
// and so do the threaded run and the read-ahead, equal to it: the only value the back-end
// hands the front-end (the gyro bias of the rotation prior) is taken
// pipeline.gyro_bias_lag_frames frames back in both modes, never "whatever is latest".
TEST(Pipeline, SequentialAndThreadedRunsAreBitIdentical) {
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 6.0;
  const std::string ds = ensureSequence("room_clean_6s_seed5", o);
  SystemConfig seq = testConfig();
  seq.pipeline.max_frames = 60;  // 3 s: initialized at 0.5 s, 50 poses; 8 runs in all
  seq.pipeline.threaded = false;
  seq.pipeline.prefetch_frames = 0;
  const RunResult a = runOn(ds, seq), c = runOn(ds, seq);
  ASSERT_GT(a.trajectory.size(), 40u);
  EXPECT_TRUE(sameBits(a.trajectory, c.trajectory))
      << "sequential rerun differs by " << maxPositionDiff(a, c) << " m";
  SystemConfig thr = testConfig();
  thr.pipeline.max_frames = seq.pipeline.max_frames;
  ASSERT_TRUE(thr.pipeline.threaded);
  ASSERT_GT(thr.pipeline.prefetch_frames, 0);
  const RunResult b = runOn(ds, thr), d = runOn(ds, thr);
  EXPECT_TRUE(sameBits(a.trajectory, b.trajectory))
      << "threaded vs sequential differ by " << maxPositionDiff(a, b) << " m";
  EXPECT_TRUE(sameBits(b.trajectory, d.trajectory))
      << "threaded rerun differs by " << maxPositionDiff(b, d) << " m";
  // A lag shorter than the queue makes the front-end wait for the back-end: still the same
  // result as sequentially with that lag.
  seq.pipeline.gyro_bias_lag_frames = thr.pipeline.gyro_bias_lag_frames = 1;
  EXPECT_TRUE(sameBits(runOn(ds, seq).trajectory, runOn(ds, thr).trajectory));
}

// A reader that fails at frame 20 (as on an image it cannot decode into gray): the run ends
// there with the reader's message in RunResult::error, what was done kept and marked partial,
// with or without the threads and the read-ahead (never std::terminate on a joinable thread).
class FailingReader : public ForwardingReader {
 public:
  using ForwardingReader::ForwardingReader;
  bool next(DatasetEvent* ev) override {
    if (!inner_.next(ev)) return false;
    if (ev->type == DatasetEvent::Type::kFrame && ev->frame.index == 20)
      throw std::runtime_error("cam0/data/x.png: unsupported channel count 2");
    return true;
  }
};

TEST(Pipeline, ReaderErrorEndsTheRunPartialWithItsMessage) {
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 6.0;
  const std::string ds = ensureSequence("room_clean_6s_seed5", o);
  std::vector<StampedPose> first;
  for (bool threaded : {true, false}) {
    for (int prefetch : {4, 0}) {
      SystemConfig cfg = testConfig();
      cfg.pipeline.threaded = threaded;
      cfg.pipeline.prefetch_frames = prefetch;
      FailingReader reader(ds);
      Runner runner(cfg, reader.calibration());
      const RunResult r = runner.run(reader);
      const std::string what =
          "threaded " + std::to_string(threaded) + " prefetch " + std::to_string(prefetch);
      EXPECT_EQ(r.error, "cam0/data/x.png: unsupported channel count 2") << what;
      EXPECT_TRUE(r.interrupted) << what;
      EXPECT_FALSE(r.success) << what;
      EXPECT_EQ(r.frames_processed, 20u) << what;
      EXPECT_GT(r.trajectory.size(), 5u) << what;
      if (first.empty()) first = r.trajectory;
      EXPECT_TRUE(sameBits(first, r.trajectory)) << what;
    }
  }
  SystemConfig bad = testConfig();
  bad.pipeline.prefetch_frames = -1;
  EurocReader reader(ds);
  Runner runner(bad, reader.calibration());
  EXPECT_THROW(runner.run(reader), std::invalid_argument);
  // A start past the end is refused before any work, naming the key and the frame count.
  SystemConfig late = testConfig();
  late.pipeline.start_frame = 100000;
  try {
    Runner(late, reader.calibration()).run(reader);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("pipeline.start_frame=100000 is past the end: ", 0), 0u)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(" has 121 stereo frames"), std::string::npos) << e.what();
  }
}

TEST(Pipeline, HeavilyDegradedSequenceCompletesAndReportsStatus) {
  sim::SimOptions o;
  o.seed = 21;
  o.duration_s = 8.0;
  o.motion = sim::MotionPreset::kFast;
  o.degradations =
      sim::parseDegradations("blur:0.9,lowlight:0.9,dynamic:0.8,occlusion:0.8,flicker:0.7");
  const std::string ds = ensureSequence("room_degraded_8s_seed21", o);
  const RunResult r = runOn(ds, testConfig());
  EXPECT_EQ(r.frames_processed, r.frames_total);
  EXPECT_FALSE(r.interrupted);
  // Whatever happened is accounted for: every frame has a pose or is counted lost.
  EXPECT_EQ(r.frames_with_pose + r.frames_lost, r.frames_processed);
  EXPECT_EQ(int(r.failure_reasons.size()), r.failures);
  for (const auto& p : r.trajectory) EXPECT_TRUE(p.T_w_b.translation().allFinite());
  const AteResult ate = ateOf(ds, r);
  std::printf("degraded: %zu/%zu frames with pose, %d restarts, success=%d, ATE %.4f m\n",
              r.frames_with_pose, r.frames_total, r.failures, int(r.success), ate.trans_m.rmse);
  // What README and docs quote (151/161, no restart, measured in session 10), with room for
  // small changes of the front-end: a run that loses tracking or drifts fails here.
  EXPECT_TRUE(r.success);
  EXPECT_GE(r.frames_with_pose, 140u);
  EXPECT_EQ(r.failures, 0);
  EXPECT_LT(ate.trans_m.rmse, 0.15);
}

// Issue #6: a textured body crosses in front of the still camera during the simulated 2 s
// standstill (moving bodies on ~15-30% of the image). Before the fix the mean image motion
// made the initializer take a "moving start" aligned to the body (1.2 m/s), the estimate
// kept that speed through the standstill (1.0 m ATE for this sequence) and the run was
// still reported as a success. Now the standstill initializer fires (median image motion),
// the zero-velocity update holds the state, and report health stays "ok".
TEST(Pipeline, DynamicSceneStandstillDoesNotDrift) {
  sim::SimOptions o;
  o.seed = 1;
  o.duration_s = 4.0;
  o.degradations = sim::parseDegradations("dynamic:0.7");
  const std::string ds = ensureSequence("room_dynamic07_4s_seed1", o);
  const RunResult r = runOn(ds, testConfig());
  // 81 frames: the first 0.5 s (10 frames) are the standstill initializer's window, so this
  // short sequence ends just under the 90% success ratio; every later frame has a pose.
  EXPECT_GE(r.frames_with_pose, r.frames_total - 11);
  EXPECT_EQ(r.failures, 0);
  ASSERT_FALSE(r.trajectory.empty());
  const auto gt = readTrajectory(*EurocReader(ds).groundTruthPath());
  ASSERT_FALSE(gt.empty());
  // The platform stands still for the first o.standstill_s (2 s): every estimated pose up
  // to then must stay where the first one is (the truth moves 0 m).
  const TimeNs t_still_end = gt.front().t + secToNs(o.standstill_s);
  double drift = 0.0;
  const Vec3 p0 = r.trajectory.front().T_w_b.translation();
  for (const auto& p : r.trajectory)
    if (p.t <= t_still_end) drift = std::max(drift, (p.T_w_b.translation() - p0).norm());
  const AteResult ate = ateOf(ds, r);
  std::printf(
      "dynamic standstill: init %s at %.2f s, drift over the standstill %.4f m, ATE %.4f m, "
      "%ld static frames, health %s\n",
      r.init_method.c_str(), r.init_time_s, drift, ate.trans_m.rmse, r.backend_health.static_frames,
      r.health.status.c_str());
  EXPECT_LT(drift, 0.05);
  EXPECT_LT(ate.trans_m.rmse, 0.05);
  EXPECT_EQ(r.init_method, "standstill");
  EXPECT_GT(r.backend_health.static_frames, 20);
  EXPECT_EQ(r.backend_health.static_speed_violations, 0);
  EXPECT_EQ(r.health.status, "ok");
}

// Stops after `stop_after` frames, like Ctrl-C would.
class StoppingReader : public ForwardingReader {
 public:
  StoppingReader(const std::string& ds, int stop_after, std::atomic<bool>* stop)
      : ForwardingReader(ds), stop_after_(stop_after), stop_(stop) {}
  bool next(DatasetEvent* e) override {
    const bool ok = inner_.next(e);
    if (ok && e->type == DatasetEvent::Type::kFrame && ++frames_ > stop_after_) stop_->store(true);
    return ok;
  }

 private:
  int stop_after_, frames_ = 0;
  std::atomic<bool>* stop_;
};

// Drops every event (frames and IMU) in [t_from, t_to): a sensor dropout.
class GapReader : public ForwardingReader {
 public:
  GapReader(const std::string& ds, double from_s, double to_s) : ForwardingReader(ds) {
    DatasetEvent e;
    EurocReader probe(ds);
    while (probe.next(&e) && e.type != DatasetEvent::Type::kFrame) {
    }
    from_ = e.frame.t + secToNs(from_s);
    to_ = e.frame.t + secToNs(to_s);
  }
  bool next(DatasetEvent* e) override {
    while (inner_.next(e)) {
      const TimeNs t = e->type == DatasetEvent::Type::kFrame ? e->frame.t : e->imu.t;
      if (t < from_ || t >= to_) return true;
    }
    return false;
  }

 private:
  TimeNs from_ = 0, to_ = 0;
};

// A 1 s dropout in the middle of the flight: the estimator restarts in a new segment,
// the report counts it, and the trajectory goes on after the gap, attached to the old one.
TEST(Pipeline, RecoversFromASensorDropoutInANewSegment) {
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 6.0;
  const std::string ds = ensureSequence("room_clean_6s_seed5", o);
  GapReader reader(ds, 3.0, 4.0);
  Runner runner(testConfig(), reader.calibration());
  const RunResult r = runner.run(reader);
  EXPECT_GE(r.failures, 1);
  EXPECT_EQ(r.segments, r.failures + 1);
  ASSERT_FALSE(r.failure_reasons.empty());
  EXPECT_NE(r.failure_reasons[0].find("gap"), std::string::npos) << r.failure_reasons[0];
  ASSERT_FALSE(r.trajectory.empty());
  const TimeNs t_gap_end = r.trajectory.front().t + secToNs(4.0);
  size_t after = 0;
  for (const auto& p : r.trajectory) after += p.t > t_gap_end ? 1 : 0;
  EXPECT_GT(after, 10u) << "no poses after the dropout";
  // The stitched trajectory stays near the truth. The new segment is attached at the last
  // good pose, so the motion during the unobserved second (ground truth: 0.79 m displacement,
  // 0.89 m path) shows up as a jump:
  // measured 0.445 m RMSE over the whole run.
  const AteResult ate = ateOf(ds, r);
  EXPECT_LT(ate.trans_m.rmse, 1.0);
  std::printf("dropout: %d restart(s) (%s), %zu poses after the gap, ATE %.3f m\n", r.failures,
              r.failure_reasons[0].c_str(), after, ate.trans_m.rmse);
}

TEST(Pipeline, InterruptedRunWritesValidPartialOutputs) {
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 6.0;
  const std::string ds = ensureSequence("room_clean_6s_seed5", o);
  std::atomic<bool> stop{false};
  StoppingReader reader(ds, 60, &stop);
  // The stop is raised by the reader when it reads frame 61: read in step with the front-end
  // (a reader thread would read, and raise it, a few frames ahead of the processing).
  SystemConfig run_cfg = testConfig();
  run_cfg.pipeline.prefetch_frames = 0;
  Runner runner(run_cfg, reader.calibration());
  const RunResult r = runner.run(reader, &stop);
  EXPECT_TRUE(r.interrupted);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.frames_processed, 60u);
  EXPECT_GT(r.trajectory.size(), 30u);

  SystemConfig cfg = testConfig();
  ConfigSchema schema;
  bindSystemConfig(schema, &cfg);
  const fs::path out = fs::temp_directory_path() / ("gvio_partial_" + std::to_string(::getpid()));
  const RunOutputs w = writeRunOutputs(out.string(), r, schema, ds, *reader.groundTruthPath());
  // The trajectory reads back and says it is partial; so does the report.
  const auto back = readTrajectory(w.trajectory);
  EXPECT_EQ(back.size(), r.trajectory.size());
  std::ifstream tin(w.trajectory);
  std::string text((std::istreambuf_iterator<char>(tin)), {});
  EXPECT_NE(text.find("partial: true"), std::string::npos);
  std::ifstream rin(w.report);
  const nlohmann::json rep = nlohmann::json::parse(rin);
  EXPECT_TRUE(rep["partial"].get<bool>());
  EXPECT_FALSE(rep["success"].get<bool>());
  EXPECT_EQ(rep["frames"]["processed"].get<int>(), 60);
  EXPECT_TRUE(rep.contains("ate_rmse_m"));
  ASSERT_TRUE(rep.contains("health"));
  EXPECT_EQ(rep["health"]["status"].get<std::string>(), "ok");
  EXPECT_FALSE(rep["health"]["diverged"].get<bool>());
  EXPECT_TRUE(rep["health"].contains("ground_truth"));
  EXPECT_TRUE(rep["config"].contains("frontend.stereo.matcher"));
  EXPECT_TRUE(fs::exists(w.plot));
  fs::remove_all(out);
}

TEST(SystemConfig, UnknownKeysAndAblationSwitches) {
  SystemConfig cfg;
  EXPECT_THROW(loadSystemConfig(&cfg, "", {"frontend.stereo.matchr=klt"}), ConfigError);
  loadSystemConfig(&cfg, "",
                   {"frontend.stereo.matcher=klt", "frontend.verifier.mode=none",
                    "frontend.covariance.weighting=false", "frontend.temporal.tracker=dense"});
  EXPECT_EQ(cfg.frontend.stereo.matcher, "klt");
  EXPECT_EQ(cfg.frontend.verifier.mode, "none");
  EXPECT_FALSE(cfg.frontend.covariance.weighting);
  EXPECT_EQ(cfg.frontend.temporal.tracker, "dense");
  // Every shipped preset loads.
  for (const char* p : {"euroc.yaml", "sim.yaml"}) {
    SystemConfig c;
    EXPECT_NO_THROW(loadSystemConfig(&c, std::string(GVIO_SOURCE_DIR) + "/configs/" + p, {})) << p;
  }
}

}  // namespace
}  // namespace gvio

namespace gvio {
namespace {

// Real EuRoC data (V1_01, 95 frames standing on the floor, rotors vibrating): the standstill
// initializer fires and the gyro bias comes out near the reference bias
// (fixture README: about [-0.00225, 0.02154, 0.07703] rad/s).
TEST(Pipeline, RealEurocStandstillInitializes) {
  const std::string ds = std::string(GVIO_SHARED_DIR) + "/fixtures/euroc/V1_01_static95";
  const RunResult r = runOn(ds, testConfig());
  EXPECT_EQ(r.init_method, "standstill");
  EXPECT_LT(r.init_time_s, 1.0);
  // The first 0.5 s (10 frames) are the standstill window; every later frame has a pose.
  // (95 frames in all, so this short excerpt ends just under the 90% success ratio.)
  EXPECT_GE(r.frames_with_pose, 85u);
  EXPECT_EQ(r.failures, 0);
  ASSERT_GT(r.trajectory.size(), 10u);
  // Standing still: the estimate must not drift.
  const Vec3 p0 = r.trajectory.front().T_w_b.translation();
  double drift = 0;
  for (const auto& p : r.trajectory) drift = std::max(drift, (p.T_w_b.translation() - p0).norm());
  EXPECT_LT(drift, 0.05);
  std::printf("real EuRoC standstill: init %s at %.2f s, max drift %.4f m\n", r.init_method.c_str(),
              r.init_time_s, drift);
}

TEST(Pipeline, MappingBuildsAndWritesAGaussianMap) {
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 6.0;
  const std::string ds = ensureSequence("room_clean_6s_seed5", o);
  SystemConfig cfg = testConfig();
  cfg.mapping.enabled = true;
  cfg.pipeline.max_frames = 80;
  const RunResult r = runOn(ds, cfg);
  ASSERT_TRUE(r.mapper);
  EXPECT_GE(r.mapped_frames, 2);
  const size_t n = r.mapper->map().gaussians().size();
  EXPECT_GT(n, 1000u);
  ConfigSchema schema;
  bindSystemConfig(schema, &cfg);
  const fs::path out = fs::temp_directory_path() / ("gvio_map_run_" + std::to_string(::getpid()));
  const RunOutputs w = writeRunOutputs(out.string(), r, schema, ds, "");
  ASSERT_FALSE(w.map.empty());
  EXPECT_EQ(readGaussianPly(w.map).size(), n);
  std::printf("mapping: %d frames mapped, %zu Gaussians\n", r.mapped_frames, n);
  fs::remove_all(out);
}

// gvio run with mapping.photometric_iters: the map is refined at the end against the kept
// keyframe images with their estimated poses; their PSNR rises and lands in report.json.
TEST(Pipeline, MapRefinementInRunRaisesKeyframePsnr) {
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 6.0;
  const std::string ds = ensureSequence("room_clean_6s_seed5", o);
  SystemConfig cfg = testConfig();
  cfg.mapping.enabled = true;
  cfg.mapping.stride_px = 8;
  cfg.mapping.photometric_iters = 8;
  cfg.mapping.photometric_params = "means";
  cfg.mapping.photometric_keyframes = 4;
  cfg.mapping.photometric_image_scale = 0.5;
  cfg.pipeline.max_frames = 80;
  const RunResult r = runOn(ds, cfg);
  ASSERT_TRUE(r.mapper);
  const MapRefinement& mr = r.mapper->refinement();
  ASSERT_TRUE(mr.done);
  EXPECT_GE(mr.keyframes_seen, 2);
  EXPECT_LE(mr.keyframes_kept, 4);
  EXPECT_EQ(mr.keyframes_seen, r.mapped_frames);
  EXPECT_EQ(mr.stats.iterations, 8);
  std::printf(
      "run refinement: %d of %d keyframes, %zu Gaussians, PSNR %.2f -> %.2f dB, %.0f ms/step\n",
      mr.keyframes_kept, mr.keyframes_seen, r.mapper->map().size(), mr.psnr_before_db,
      mr.psnr_after_db, mr.stats.mean_iter_ms);
  EXPECT_GT(mr.psnr_after_db, mr.psnr_before_db + 0.2);
  EXPECT_GT(mr.stats.mean_shift_m, 0.0);
  ConfigSchema schema;
  bindSystemConfig(schema, &cfg);
  const fs::path out =
      fs::temp_directory_path() / ("gvio_map_refine_" + std::to_string(::getpid()));
  const RunOutputs w = writeRunOutputs(out.string(), r, schema, ds, "");
  const nlohmann::json rep = nlohmann::json::parse(std::ifstream(w.report));
  const nlohmann::json& j = rep.at("mapping").at("refinement");
  EXPECT_EQ(j.at("params"), "means");
  EXPECT_EQ(j.at("iterations"), 8);
  EXPECT_DOUBLE_EQ(j.at("keyframe_psnr_after_db").get<double>(), mr.psnr_after_db);
  EXPECT_EQ(j.at("image_size")[0], 376);
  // map.ply holds the refined primitives.
  const std::vector<Gaussian> ply = readGaussianPly(w.map);
  const std::vector<Gaussian> refined = r.mapper->gaussians();
  ASSERT_EQ(ply.size(), refined.size());
  EXPECT_NEAR(ply[0].mean.x(), refined[0].mean.x(), 1e-6);
  EXPECT_NE(runSummary(r, nullptr).find("keyframe PSNR"), std::string::npos);
  fs::remove_all(out);
}

// The same 6 s room and mapping setup as above (the duplicates tool pairs them): each mapping
// test states its whole configuration.
TEST(Pipeline, BadMappingConfigurationIsNamed) {
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 6.0;
  const std::string ds = ensureSequence("room_clean_6s_seed5", o);
  SystemConfig cfg = testConfig();
  cfg.mapping.enabled = true;
  cfg.mapping.photometric_image_scale = 1.5;
  try {
    runOn(ds, cfg);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "mapping.photometric_image_scale must be in (0, 1], got 1.5");
  }
  // An unknown parameter set is refused when the configuration is read.
  SystemConfig c2;
  EXPECT_THROW(loadSystemConfig(&c2, "", {"mapping.photometric_params=colours"}), std::exception);
}

}  // namespace
}  // namespace gvio
