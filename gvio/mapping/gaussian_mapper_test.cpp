// The mapper end to end on a short simulated room sequence with ground-truth poses.
#include "gvio/mapping/gaussian_mapper.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/mapping/gaussian_ply.hpp"
#include "gvio/mapping/map_experiment.hpp"
#include "gvio/sim/simulator.hpp"
#include "gvio/sim/truth.hpp"

namespace gvio {
namespace {

namespace fs = std::filesystem;

// Removes the simulated sequence when the test binary exits.
struct RemoveAtExit {
  std::string dir;
  ~RemoveAtExit() {
    std::error_code ec;
    if (!dir.empty()) fs::remove_all(dir, ec);
  }
};

// A clean 1.2 s room sequence with depth truth, simulated once for the whole binary.
const std::string& cleanRoom() {
  static RemoveAtExit cleanup;
  static const std::string dir = [] {
    const fs::path d = fs::temp_directory_path() /
                        ("gvio_mapping_test_room_" + std::to_string(::getpid()));  // per process: ctest -j
    fs::remove_all(d);
    sim::SimOptions o;
    o.out_dir = d.string();
    o.seed = 5;
    o.duration_s = 1.2;
    o.standstill_s = 0.0;
    o.motion = sim::MotionPreset::kMedium;
    o.noise_free = false;
    o.truth = true;
    o.threads = 2;
    cleanup.dir = d.string();
    sim::simulate(o);
    return d.string();
  }();
  return dir;
}

cv::Mat truthDepth(const std::string& dataset, TimeNs t) {
  const fs::path p = fs::path(dataset) / "mav0" / "truth" / "depth" / (std::to_string(t) + ".bin");
  return fs::exists(p) ? sim::readDepthImage(p.string()) : cv::Mat();
}

TEST(GaussianMapper, BuildsABoundedMapFromKeyframesAndWritesIt) {
  EurocReader reader(cleanRoom());
  const std::vector<StampedPose> gt = readTrajectory(*reader.groundTruthPath());
  MappingConfig cfg;
  cfg.stride_px = 8;
  cfg.max_gaussians = 3000;
  FrontendConfig fe;
  GaussianMapper mapper(cfg, fe, reader.calibration().stereo);
  DatasetEvent ev;
  int kfs = 0;
  while (reader.next(&ev) && kfs < 3) {
    if (ev.type != DatasetEvent::Type::kFrame || ev.frame.index % 5 != 0) continue;
    SE3 T_w_b;
    ASSERT_TRUE(interpolatePose(gt, ev.frame.t, &T_w_b));
    mapper.addKeyframe(ev.frame, T_w_b);
    ++kfs;
  }
  const MappingStats& st = mapper.stats();
  EXPECT_EQ(st.keyframes, 3);
  const int grid = ((752 - 8 + 7) / 8) * ((480 - 8 + 7) / 8);
  EXPECT_EQ(st.verify.checked, 3 * grid);
  EXPECT_EQ(st.triangulation.attempted, st.verify.accepted);
  EXPECT_GT(st.triangulation.ok, 0.5 * st.verify.checked);  // a textured room, all in range
  EXPECT_LE(mapper.map().size(), 3000u);                    // the cap holds
  EXPECT_GT(mapper.map().droppedEntries(), 0);
  EXPECT_GT(mapper.map().fusedSamples(), 0);  // keyframes overlap
  const std::string ply = (fs::temp_directory_path() /
                           ("gvio_mapping_test_map_" + std::to_string(::getpid()) + ".ply")).string();
  mapper.writePly(ply);
  EXPECT_EQ(readGaussianPly(ply).size(), mapper.map().size());
  fs::remove(ply);
}

// The mapper keeps at most photometric_keyframes images, evenly thinned, at the reduced
// resolution, and refine() raises their PSNR; the refined map is what writePly writes.
TEST(GaussianMapper, KeepsBoundedKeyframeImagesAndRefinesAgainstThem) {
  EurocReader reader(cleanRoom());
  const std::vector<StampedPose> gt = readTrajectory(*reader.groundTruthPath());
  MappingConfig cfg;
  cfg.stride_px = 8;
  cfg.photometric_iters = 6;
  cfg.photometric_keyframes = 4;
  cfg.photometric_image_scale = 0.5;
  cfg.photometric_params = "means";
  GaussianMapper mapper(cfg, FrontendConfig{}, reader.calibration().stereo);
  DatasetEvent ev;
  int kfs = 0;
  while (reader.next(&ev) && kfs < 10) {
    if (ev.type != DatasetEvent::Type::kFrame || ev.frame.index % 2 != 0) continue;
    SE3 T_w_b;
    ASSERT_TRUE(interpolatePose(gt, ev.frame.t, &T_w_b));
    mapper.addKeyframe(ev.frame, T_w_b);
    ++kfs;
    EXPECT_LE(mapper.keptKeyframes(), 4u);
  }
  EXPECT_EQ(mapper.keptKeyframes(), 3u);  // keyframes 0, 4, 8 of 10 (every 4th after thinning twice)
  const std::vector<Gaussian> before = mapper.gaussians();
  const MapRefinement& r = mapper.refine();
  ASSERT_TRUE(r.done);
  EXPECT_EQ(r.keyframes_kept, 3);
  EXPECT_EQ(r.keyframes_seen, 10);
  EXPECT_EQ(r.image_width, 376);
  EXPECT_EQ(r.image_height, 240);
  EXPECT_EQ(r.stats.iterations, 6);
  std::printf("mapper refinement: %zu Gaussians, keyframe PSNR %.2f -> %.2f dB, %.0f ms/step\n",
              before.size(), r.psnr_before_db, r.psnr_after_db, r.stats.mean_iter_ms);
  EXPECT_GT(r.psnr_after_db, r.psnr_before_db + 0.2);
  const std::vector<Gaussian> after = mapper.gaussians();
  ASSERT_EQ(after.size(), before.size());
  EXPECT_NE(after[0].mean, before[0].mean);
  const std::string ply = (fs::temp_directory_path() /
                           ("gvio_mapping_test_refined_" + std::to_string(::getpid()) + ".ply")).string();
  mapper.writePly(ply);
  const std::vector<Gaussian> read = readGaussianPly(ply);
  ASSERT_EQ(read.size(), after.size());
  EXPECT_NEAR(read[0].opacity, after[0].opacity, 1e-5);
  fs::remove(ply);
}

TEST(GaussianMapper, RejectsBadConfiguration) {
  const RigCalibration rig = eurocRig();
  MappingConfig cfg;
  FrontendConfig fe;
  cfg.matcher = "klt";
  EXPECT_THROW(GaussianMapper(cfg, fe, rig.stereo), std::invalid_argument);
  cfg.matcher = "searaft";  // no learned factory installed
  EXPECT_THROW(GaussianMapper(cfg, fe, rig.stereo), std::runtime_error);
  cfg.matcher = "dense";
  cfg.covariance_mode = "round";
  EXPECT_THROW(GaussianMapper(cfg, fe, rig.stereo), std::invalid_argument);
  cfg.covariance_mode = "uncertainty";
  cfg.photometric_image_scale = 0.0;
  EXPECT_THROW(GaussianMapper(cfg, fe, rig.stereo), std::invalid_argument);
}

// The measured comparison on a short clean sequence; thresholds set from measurement (see
// docs/mapping.md): the map must be near the true surface, the covariances roughly
// calibrated, and the held-out rendering recognisably the scene.
TEST(MapExperiment, CleanRoomHeldOutQualitySurfaceErrorAndCoverage) {
  MapExperimentOptions o;
  o.dataset = cleanRoom();
  o.keyframe_every = 4;
  o.max_eval_frames = 3;
  o.mapping.stride_px = 4;
  o.truth_depth = [&](TimeNs t) { return truthDepth(o.dataset, t); };
  if (const char* dir = std::getenv("GVIO_MAPPING_TEST_OUT")) o.out_dir = dir;
  const MapExperimentResult r = runMapExperiment(o);
  const TriangulationCounts& t = r.triangulation;
  std::printf(
      "verify: checked %d accepted %d invalid %d unc %d epi %d depth %d; triangulation: "
      "ok %d no_bearing %d dlt %d range %d ill %d\n",
      r.verify.checked, r.verify.accepted, r.verify.invalid, r.verify.rejected_uncertainty,
      r.verify.rejected_epipolar, r.verify.rejected_depth, t.ok, t.no_bearing, t.dlt_failed,
      t.depth_range, t.ill_conditioned);
  ASSERT_EQ(r.modes.size(), 3u);
  EXPECT_EQ(r.keyframes, 7);
  EXPECT_EQ(r.eval_frames.size(), 3u);
  EXPECT_TRUE(r.has_truth);
  EXPECT_TRUE(r.warnings.empty());
  for (const ModeScore& m : r.modes) {
    std::printf(
        "%-12s gaussians %zu psnr %.2f ssim %.3f covered %.3f surface mean %.4f median "
        "%.4f (n %d) coverage %.3f median_d2 %.2f scale95 %.2f\n",
        m.mode.c_str(), m.gaussians, m.render.mean_psnr, m.render.mean_ssim, m.render.mean_covered,
        m.surface.mean_m, m.surface.median_m, m.surface.evaluated, m.coverage.inside_95,
        m.coverage.median_d2, m.coverage.scale_for_95);
    EXPECT_EQ(m.render.frames.size(), 3u);
    EXPECT_GT(m.surface.evaluated, 0.5 * m.gaussians);
  }
  // Measured (Release, this sequence): PSNR 16.8-17.4 dB, covered 0.87, surface median 3.6 cm,
  // 95% coverage 0.987; the bars leave ~2.5 dB and ~50% margins.
  const ModeScore& u = r.modes[0];
  EXPECT_EQ(u.mode, "uncertainty");
  EXPECT_GT(u.render.mean_psnr, 14.0);
  EXPECT_GT(u.render.mean_ssim, 0.4);
  EXPECT_GT(u.render.mean_covered, 0.75);
  EXPECT_LT(u.surface.median_m, 0.06);
  EXPECT_GT(u.coverage.inside_95, 0.85);
  EXPECT_GT(u.coverage.evaluated, 50000);
  // Reported, not asserted: on DIS the more certain half (by eq. 13) is NOT nearer the true
  // surface (measured 4.3 vs 3.6 cm median) -- see docs/mapping.md.
  std::printf("certain half: mean %.4f median %.4f\n", u.surface.mean_certain_half_m,
              u.surface.median_certain_half_m);
  EXPECT_GT(u.surface.median_certain_half_m, 0.0);
  // The isotropic spheres of fixed size are no calibrated uncertainty: far fewer true points
  // fall inside their "95%" sphere than inside the propagated ellipsoids.
  EXPECT_LT(r.modes[1].coverage.inside_95, u.coverage.inside_95 - 0.1);
}

}  // namespace
}  // namespace gvio
