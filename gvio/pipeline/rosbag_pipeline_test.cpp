// End to end through a ROS 1 bag: a simulated sequence (exact truth) written as a
// VIODE-style bag, opened the way `gvio run --dataset x.bag` does (calibration found beside
// the bag), run through the pipeline, and compared with the same sequence read from its ASL
// folder: the bag path must change nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "gvio/eval/ate.hpp"
#include "gvio/io/dataset_open.hpp"
#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/rosbag_io.hpp"
#include "gvio/pipeline/runner.hpp"
#include "gvio/pipeline/system_config.hpp"
#include "gvio/sim/simulator.hpp"
#include "gvio_testing/sim_sequence.hpp"

namespace gvio {
namespace {
namespace fs = std::filesystem;

TEST(RosbagPipeline, SimulatedBagRunsLikeItsAslFolder) {
  if (!rosbagSupported()) GTEST_SKIP() << "built without the ROS 1 bag libraries";
  const fs::path root = fs::temp_directory_path() / ("gvio_bag_e2e_" + std::to_string(::getpid()));
  fs::remove_all(root);
  sim::SimOptions o;
  o.seed = 5;
  o.duration_s = 8.0;
  o.out_dir = test_support::ensureSequence("room_8s_seed5_bag", o);
  RosbagWriteOptions w;
  w.compression = "lz4";
  const std::string bag = (root / "bag" / "sequence.bag").string();
  EXPECT_EQ(convertToRosbag(o.out_dir, bag, w), 161u);

  SystemConfig cfg;
  cfg.pipeline.progress = false;
  cfg.pipeline.threaded = false;  // deterministic: the two runs must agree exactly
  cfg.backend.max_solver_time_s = 1e3;
  auto bag_reader = openDataset(bag, cfg.dataset);
  EXPECT_EQ(bag_reader->numFrames(), 161u);
  ASSERT_TRUE(bag_reader->groundTruthPath());
  EurocReader asl_reader(o.out_dir);
  Runner a(cfg, asl_reader.calibration()), b(cfg, bag_reader->calibration());
  const RunResult ra = a.run(asl_reader, nullptr);
  const RunResult rb = b.run(*bag_reader, nullptr);
  ASSERT_TRUE(rb.success) << rb.frames_with_pose << "/" << rb.frames_total;
  EXPECT_EQ(rb.frames_processed, ra.frames_processed);
  const AteResult ate_a = evaluateAte(readTrajectory(*asl_reader.groundTruthPath()), ra.trajectory);
  const AteResult ate_b =
      evaluateAte(readTrajectory(*bag_reader->groundTruthPath()), rb.trajectory);
  std::printf("8 s room: ATE from the ASL folder %.5f m, from the lz4 bag %.5f m (%zu poses)\n",
              ate_a.trans_m.rmse, ate_b.trans_m.rmse, ate_b.matched);
  EXPECT_LT(ate_b.trans_m.rmse, 0.05);
  EXPECT_NEAR(ate_b.trans_m.rmse, ate_a.trans_m.rmse, 1e-9);
  ASSERT_EQ(ra.trajectory.size(), rb.trajectory.size());
  double worst = 0;
  for (size_t i = 0; i < ra.trajectory.size(); ++i) {
    EXPECT_EQ(ra.trajectory[i].t, rb.trajectory[i].t);
    worst = std::max(
        worst,
        (ra.trajectory[i].T_w_b.translation() - rb.trajectory[i].T_w_b.translation()).norm());
  }
  EXPECT_LT(worst, 1e-9);
  fs::remove_all(root);
}

// The dataset presets load, name their layout, and their calibration files resolve in
// configs/ and hold the published values (TUM-VI's checked against the shared fixture copy).
TEST(DatasetPresets, LoadAndPointAtTheirCalibrations) {
  const std::string configs = std::string(GVIO_SOURCE_DIR) + "/configs";
  for (const auto& [file, format] : {std::pair{"tumvi.yaml", "tumvi"},
                                     {"4seasons.yaml", "4seasons"},
                                     {"viode.yaml", "rosbag"},
                                     {"euroc.yaml", "auto"},
                                     {"sim.yaml", "auto"}}) {
    SystemConfig c;
    ASSERT_NO_THROW(loadSystemConfig(&c, configs + "/" + file, {})) << file;
    EXPECT_EQ(c.dataset.format, format) << file;
    EXPECT_EQ(c.pipeline.max_time_gap_s, SystemConfig{}.pipeline.max_time_gap_s) << file;
  }
  SystemConfig viode;
  loadSystemConfig(&viode, configs + "/viode.yaml", {});
  EXPECT_EQ(viode.dataset.imu_gyro_noise_density, 0.05);
  const StereoCalibration v = readKalibrCamchain(configs + "/" + viode.dataset.calibration);
  EXPECT_NEAR(v.baseline(), 0.05, 1e-15);
  EXPECT_EQ(v.camera(0).width(), 752);
  // Body x is the optical axis: a point 10 m ahead of the body projects to the centre.
  Vec2 uv;
  ASSERT_TRUE(v.camera(0).project(v.T_b_c(0).inverse() * Vec3(10, 0, 0), &uv));
  EXPECT_NEAR((uv - Vec2(376, 240)).norm(), 0.0, 1e-9);
  SystemConfig tum;
  loadSystemConfig(&tum, configs + "/tumvi.yaml", {});
  const StereoCalibration t = readKalibrCamchain(configs + "/" + tum.dataset.calibration);
  const StereoCalibration ref = readKalibrCamchain(
      std::string(GVIO_SHARED_DIR) + "/fixtures/calib/tum_vi/kalibr_imucam_chain.yaml");
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(t.camera(i).params(), ref.camera(i).params());
    EXPECT_LT((t.T_b_c(i).matrix() - ref.T_b_c(i).matrix()).norm(), 1e-15);
  }
  const ImuCalibration imu_ref =
      readKalibrImu(std::string(GVIO_SHARED_DIR) + "/fixtures/calib/tum_vi/kalibr_imu_chain.yaml");
  EXPECT_EQ(tum.dataset.imu_accel_noise_density, imu_ref.accel_noise_density);
  EXPECT_EQ(tum.dataset.imu_gyro_random_walk, imu_ref.gyro_random_walk);
}

}  // namespace
}  // namespace gvio
