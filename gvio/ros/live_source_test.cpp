// The live source of `gvio ros` without ROS: pairing, ordering, waiting, dropping, bad input
// and time resets; and the pipeline fed through it equals the pipeline on the files.
#include "gvio/ros/live_source.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/pipeline/runner.hpp"
#include "gvio_testing/sim_sequence.hpp"

namespace gvio {
namespace {

constexpr TimeNs kMs = 1000000;

RigCalibration smallRig() {
  RigCalibration rig;
  auto cam = std::shared_ptr<const CameraModel>(
      makeCamera("pinhole", "none", 64, 48, {50, 50, 32, 24}, {}));
  rig.stereo = StereoCalibration(cam, cam, SE3(), SE3(Mat3::Identity(), Vec3(0.1, 0, 0)));
  return rig;
}

cv::Mat image(int w = 64, int h = 48) { return cv::Mat(h, w, CV_8UC1, cv::Scalar(7)); }

ImuSample imu(TimeNs t) {
  ImuSample s;
  s.t = t;
  s.accel = Vec3(0, 0, 9.81);
  return s;
}

LiveSourceOptions fastOptions() {
  LiveSourceOptions o;
  o.imu_wait_s = 0.05;
  return o;
}

TEST(LiveSource, PairsByStampAndDeliversTheImuUpToEachFrameFirst) {
  LiveSource src(smallRig(), fastOptions());
  for (TimeNs t = 0; t <= 150 * kMs; t += 10 * kMs) EXPECT_EQ(src.pushImu(imu(t + kMs)), "");
  EXPECT_EQ(src.pushImage(0, 100 * kMs, image()), "");
  EXPECT_EQ(src.pushImage(1, 100 * kMs + kMs / 2, image()), "");  // within 1 ms: a pair
  src.close();
  DatasetEvent ev;
  std::vector<TimeNs> imu_t;
  while (src.next(&ev) && ev.type == DatasetEvent::Type::kImu) imu_t.push_back(ev.imu.t);
  ASSERT_EQ(ev.type, DatasetEvent::Type::kFrame);
  EXPECT_EQ(ev.frame.t, 100 * kMs);  // the left stamp
  EXPECT_EQ(ev.frame.index, 0);
  ASSERT_EQ(imu_t.size(), 10u);  // 1, 11, ..., 91 ms; the later samples wait for a frame
  EXPECT_EQ(imu_t.back(), 91 * kMs);
  EXPECT_FALSE(src.next(&ev));  // closed: IMU after the last frame is not delivered
  const LiveSourceStats s = src.stats();
  EXPECT_EQ(s.frames_paired, 1u);
  EXPECT_EQ(s.frames_delivered, 1u);
  EXPECT_EQ(s.frames_without_imu, 0u);
}

TEST(LiveSource, AFrameWaitsForTheImuAtMostImuWait) {
  LiveSource src(smallRig(), fastOptions());
  src.pushImu(imu(90 * kMs));
  src.pushImage(0, 100 * kMs, image());
  src.pushImage(1, 100 * kMs, image());
  DatasetEvent ev;
  ASSERT_TRUE(src.next(&ev));
  EXPECT_EQ(ev.type, DatasetEvent::Type::kImu);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(src.next(&ev));  // no IMU at or after 100 ms: waits imu_wait_s, then goes on
  EXPECT_EQ(ev.type, DatasetEvent::Type::kFrame);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(45));
  EXPECT_EQ(src.stats().frames_without_imu, 1u);
  // IMU that comes in time ends the wait at once.
  src.pushImage(0, 150 * kMs, image());
  src.pushImage(1, 150 * kMs, image());
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    src.pushImu(imu(155 * kMs));
  });
  ASSERT_TRUE(src.next(&ev));
  late.join();
  EXPECT_EQ(ev.type, DatasetEvent::Type::kFrame);
  EXPECT_EQ(ev.frame.t, 150 * kMs);
  EXPECT_EQ(src.stats().frames_without_imu, 1u);
}

TEST(LiveSource, ANewFrameDropsTheOldestWhenThePipelineIsBehind) {
  LiveSourceOptions o = fastOptions();
  o.max_pending_frames = 2;
  LiveSource src(smallRig(), o);
  for (int k = 1; k <= 5; ++k) {
    src.pushImage(0, k * 50 * kMs, image());
    src.pushImage(1, k * 50 * kMs, image());
  }
  src.pushImu(imu(300 * kMs));
  src.close();
  DatasetEvent ev;
  std::vector<TimeNs> frames;
  while (src.next(&ev))
    if (ev.type == DatasetEvent::Type::kFrame) frames.push_back(ev.frame.t);
  EXPECT_EQ(frames, (std::vector<TimeNs>{200 * kMs, 250 * kMs}));  // the newest two
  const LiveSourceStats s = src.stats();
  EXPECT_EQ(s.frames_paired, 5u);
  EXPECT_EQ(s.frames_dropped, 3u);
  EXPECT_EQ(s.frames_delivered + s.frames_dropped, s.frames_paired);
  bool named = false;
  for (const auto& w : src.warnings())
    named |= w.find("dropped because the pipeline was behind: 3 of 5") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(LiveSource, BadInputIsDroppedWithWhatIsWrong) {
  LiveSource src(smallRig(), fastOptions());
  EXPECT_NE(src.pushImage(0, 10 * kMs, image(32, 48)).find("wrong size"), std::string::npos);
  EXPECT_NE(src.pushImage(0, 10 * kMs, cv::Mat(48, 64, CV_16UC1)).find("wrong size"),
            std::string::npos);
  EXPECT_NE(src.pushImage(1, 0, image()).find("without a header stamp"), std::string::npos);
  ImuSample nan = imu(5 * kMs);
  nan.gyro.x() = std::nan("");
  EXPECT_NE(src.pushImu(nan).find("NaN"), std::string::npos);
  ImuSample wild = imu(5 * kMs);
  wild.accel.z() = 1e6;
  EXPECT_NE(src.pushImu(wild).find("implausible"), std::string::npos);
  EXPECT_EQ(src.pushImu(imu(20 * kMs)), "");
  EXPECT_NE(src.pushImu(imu(19 * kMs)).find("do not increase"), std::string::npos);
  EXPECT_NE(src.pushImu(imu(20 * kMs)).find("do not increase"), std::string::npos);
  src.rejectImage(0, "encoding 'yuv422' is not supported");
  const LiveSourceStats s = src.stats();
  EXPECT_EQ(s.images_rejected[0], 3u);
  EXPECT_EQ(s.images_rejected[1], 1u);
  EXPECT_EQ(s.imu_rejected, 4u);
  EXPECT_EQ(s.time_resets, 0u);
  std::string all;
  for (const auto& w : src.warnings()) all += w + "\n";
  EXPECT_NE(all.find("cam0: images of the wrong size dropped: 2 (first: 32x48, calibration 64x48)"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("yuv422"), std::string::npos) << all;
}

TEST(LiveSource, AStreamJumpingBackResetsAndTheOthersOldMessagesAreDropped) {
  LiveSource src(smallRig(), fastOptions());
  const TimeNs t1 = 10000 * kMs;
  src.pushImu(imu(t1));
  src.pushImage(0, t1, image());                // pending, no partner yet
  EXPECT_EQ(src.pushImu(imu(1000 * kMs)), "");  // 9 s back: a new epoch
  EXPECT_EQ(src.stats().time_resets, 1u);
  // The right camera still sends the old epoch: dropped until its stamps come back too.
  EXPECT_NE(src.pushImage(1, t1, image()).find("before a time reset"), std::string::npos);
  EXPECT_EQ(src.pushImage(0, 1010 * kMs, image()), "");
  EXPECT_EQ(src.pushImage(1, 1010 * kMs, image()), "");
  src.pushImu(imu(1020 * kMs));
  src.close();
  DatasetEvent ev;
  std::vector<TimeNs> frames;
  while (src.next(&ev))
    if (ev.type == DatasetEvent::Type::kFrame) frames.push_back(ev.frame.t);
  EXPECT_EQ(frames, std::vector<TimeNs>{1010 * kMs});
}

TEST(LiveSource, UnpairedImagesAreDroppedAndCounted) {
  LiveSource src(smallRig(), fastOptions());
  src.pushImage(0, 100 * kMs, image());  // its partner never comes
  src.pushImage(1, 150 * kMs, image());
  src.pushImage(0, 150 * kMs, image());
  src.pushImu(imu(200 * kMs));
  src.close();
  DatasetEvent ev;
  int frames = 0;
  while (src.next(&ev)) frames += ev.type == DatasetEvent::Type::kFrame;
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(src.stats().images_unpaired, 1u);
}

// The cached 6 s clean room of the pipeline tests, and their configuration: the solver bound
// by iterations only, so results do not depend on machine load.
std::string cleanRoom6s() {
  sim::SimOptions so;
  so.seed = 5;
  so.duration_s = 6.0;
  return test_support::ensureSequence("room_clean_6s_seed5", so);
}
SystemConfig testConfig() {
  SystemConfig cfg;
  cfg.pipeline.progress = false;
  cfg.backend.max_solver_time_s = 1e3;
  return cfg;
}

// The pipeline on the live source, fed by another thread as fast as it can push, gives the
// same trajectory as on the files, bit for bit (nothing dropped: a large pending budget);
// the frame callback sees every frame, with the poses of the trajectory.
TEST(LiveSource, ThePipelineOnTheLiveSourceEqualsThePipelineOnTheFiles) {
  const std::string ds = cleanRoom6s();
  SystemConfig cfg = testConfig();
  cfg.pipeline.max_frames = 60;
  EurocReader files(ds);
  const RunResult ref = Runner(cfg, files.calibration()).run(files);
  ASSERT_GT(ref.trajectory.size(), 40u);

  LiveSourceOptions o;
  o.max_pending_frames = 10000;
  o.name = "live test";
  EurocReader feed(ds);
  LiveSource live(feed.calibration(), o);
  std::thread producer([&] {
    DatasetEvent ev;
    int frames = 0;
    while (frames < 60 && feed.next(&ev)) {
      if (ev.type == DatasetEvent::Type::kImu) {
        EXPECT_EQ(live.pushImu(ev.imu), "");
      } else {
        ++frames;
        EXPECT_EQ(live.pushImage(1, ev.frame.t, ev.frame.right), "");  // right first
        EXPECT_EQ(live.pushImage(0, ev.frame.t, ev.frame.left), "");
      }
    }
    // The IMU past the last frame, as a live IMU keeps streaming.
    for (int k = 0; k < 3 && feed.next(&ev);)
      k += ev.type == DatasetEvent::Type::kImu ? (live.pushImu(ev.imu), 1) : 0;
    live.close();
  });
  cfg.pipeline.max_frames = 0;
  Runner runner(cfg, live.calibration());
  std::vector<FrameUpdate> updates;
  runner.setFrameCallback([&](const FrameUpdate& u) { updates.push_back(u); },
                          FrameCallbackOptions{true, true});
  const RunResult r = runner.run(live);
  producer.join();
  EXPECT_EQ(r.frames_total, 60u);
  EXPECT_EQ(r.frames_processed, 60u);
  EXPECT_EQ(r.success, ref.success);
  ASSERT_EQ(r.trajectory.size(), ref.trajectory.size());
  for (size_t i = 0; i < r.trajectory.size(); ++i) {
    ASSERT_EQ(r.trajectory[i].t, ref.trajectory[i].t);
    EXPECT_EQ(r.trajectory[i].T_w_b.translation(), ref.trajectory[i].T_w_b.translation()) << i;
  }
  ASSERT_EQ(updates.size(), 60u);
  size_t posed = 0, with_cov = 0, with_landmarks = 0;
  for (const FrameUpdate& u : updates) {
    if (!u.has_pose) continue;
    EXPECT_EQ(u.t, r.trajectory[posed].t);
    EXPECT_EQ(u.T_w_b.translation(), r.trajectory[posed].T_w_b.translation());
    ++posed;
    if (u.has_covariance) {
      ++with_cov;
      EXPECT_TRUE(u.covariance.isApprox(u.covariance.transpose(), 1e-9));
      EXPECT_GT(u.covariance.diagonal().minCoeff(), 0.0);
    }
    with_landmarks += !u.landmarks.empty();
    EXPECT_EQ(u.status, "tracking");
  }
  EXPECT_EQ(posed, r.trajectory.size());
  EXPECT_EQ(with_cov, posed);
  EXPECT_GT(with_landmarks, posed / 2);
  EXPECT_EQ(updates.front().status, "initializing");
}

// Stamps going back (a looped recording): the pipeline restarts the estimator and tracks
// the second pass too.
TEST(LiveSource, AReplayJumpingBackRestartsTheEstimatorCleanly) {
  const std::string ds = cleanRoom6s();
  const SystemConfig cfg = testConfig();
  EurocReader calib(ds);
  LiveSourceOptions o;
  o.max_pending_frames = 10000;
  LiveSource live(calib.calibration(), o);
  std::thread producer([&] {
    for (int pass = 0; pass < 2; ++pass) {
      // A reset drops the frames still waiting (counted): let the pipeline take pass 1 first.
      while (live.stats().frames_delivered < size_t(40 * pass))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      EurocReader feed(ds);
      DatasetEvent ev;
      int frames = 0;
      while (frames < 40 && feed.next(&ev)) {
        if (ev.type == DatasetEvent::Type::kImu) {
          live.pushImu(ev.imu);
        } else {
          ++frames;
          live.pushImage(0, ev.frame.t, ev.frame.left);
          live.pushImage(1, ev.frame.t, ev.frame.right);
        }
      }
      for (int k = 0; k < 3 && feed.next(&ev);)
        k += ev.type == DatasetEvent::Type::kImu ? (live.pushImu(ev.imu), 1) : 0;
    }
    live.close();
  });
  const RunResult r = Runner(cfg, live.calibration()).run(live);
  producer.join();
  EXPECT_EQ(live.stats().time_resets, 1u);
  EXPECT_EQ(r.frames_processed, 80u);
  EXPECT_EQ(r.failures, 1);
  EXPECT_EQ(r.segments, 2);
  ASSERT_FALSE(r.failure_reasons.empty());
  EXPECT_NE(r.failure_reasons[0].find("time went back"), std::string::npos) << r.failure_reasons[0];
  // Both passes tracked: each initializes from its standstill after 0.5 s (10 frames) and
  // has poses for the other 30 (measured 60 in all); one pass alone would give 30.
  EXPECT_GE(r.trajectory.size(), 56u);
}

}  // namespace
}  // namespace gvio
