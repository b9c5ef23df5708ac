// `gvio sim`: a synthetic stereo-inertial sequence in EuRoC's layout (docs/simulator.md), or
// as a VIODE-style ROS 1 bag (--format rosbag).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "apps/commands.hpp"
#include "gvio/io/rosbag_io.hpp"
#include "gvio/sim/simulator.hpp"

namespace gvio::cli {

void addSim(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand(
      "sim", "Simulate a stereo-inertial sequence in EuRoC's ASL layout (exact ground truth)");
  struct Args {
    sim::SimOptions o;
    std::string scene = "room", motion = "medium", degrade;
    std::string format = "asl", compression = "none";
    std::string imu_error_terms = "scale,misalignment,gsensitivity,steps";
    std::string extrinsics_error;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--out", args->o.out_dir, "Output folder (gets mav0/ and README.md)")->required();
  cmd->add_option("--seed", args->o.seed, "Random seed (same seed, same bytes)")
      ->capture_default_str();
  cmd->add_option("--duration", args->o.duration_s, "Seconds to simulate")->capture_default_str();
  cmd->add_option("--scene", args->scene, "room | street")->capture_default_str();
  cmd->add_option("--motion", args->motion, "slow | medium | fast (EuRoC easy/medium/difficult)")
      ->capture_default_str();
  cmd->add_option("--trajectory", args->o.trajectory_file,
                  "Render along a recorded trajectory (TUM or EuRoC ground-truth CSV)");
  cmd->add_option("--imu-from", args->o.imu_from,
                  "Use this dataset's real IMU (with --trajectory of the same sequence)");
  cmd->add_option("--degrade", args->degrade,
                  "name[:strength][@t0-t1],... names: blur illumination flicker exposure "
                  "lowlight dynamic occlusion lowtexture vignette autoexposure specular "
                  "repetitive textureless nearobjects");
  cmd->add_option("--textures", args->o.textures_dir,
                  "Map the photos (PNG/JPEG) of this folder onto the surfaces (2 m tiles)");
  cmd->add_flag("--noise-free", args->o.noise_free, "No IMU or image noise, zero biases");
  cmd->add_flag("--truth", args->o.truth, "Also write per-frame depth (mav0/truth/depth)");
  cmd->add_option("--standstill", args->o.standstill_s, "Seconds standing still at the start")
      ->capture_default_str();
  cmd->add_option("--threads", args->o.threads, "Rendering threads")->capture_default_str();
  cmd->add_option("--time-offset", args->o.time_offset_s,
                  "Camera-IMU time offset S (s): t_imu = t_cam + S (Kalibr); images exposed at "
                  "true time t are stamped t - S; not written to sensor.yaml")
      ->capture_default_str();
  cmd->add_option("--trigger-offset", args->o.trigger_offset_s,
                  "cam1 exposes S seconds after cam0; both images carry cam0's stamp")
      ->capture_default_str();
  cmd->add_option("--imu-errors", args->o.imu_error_level,
                  "IMU scale/misalignment/g-sensitivity/bias-step level in [0,1] (1: poor "
                  "consumer MEMS; docs/simulator.md)")
      ->capture_default_str();
  cmd->add_option("--extrinsics-error", args->extrinsics_error,
                  "DEG,M: sensor.yaml's camera-IMU extrinsics off by DEG degrees and M metres "
                  "(random axis and direction; left-right exact; images use the true rig)");
  cmd->add_option("--imu-error-terms", args->imu_error_terms,
                  "Terms --imu-errors draws: scale,misalignment,gsensitivity,steps")
      ->capture_default_str();
  cmd->add_option("--format", args->format,
                  "asl (EuRoC folders) | rosbag (VIODE-style <out>/sequence.bag: /cam0/image_raw, "
                  "/cam1/image_raw bgr8, /imu0, /odometry truth; camchain.yaml + imu.yaml beside)")
      ->check(CLI::IsMember({"asl", "rosbag"}))
      ->capture_default_str();
  cmd->add_option("--compression", args->compression, "rosbag chunks: none | bz2 | lz4")
      ->check(CLI::IsMember({"none", "bz2", "lz4"}))
      ->capture_default_str();
  cmd->callback([args, rc] {
    sim::SimOptions o = args->o;
    o.scene = sim::parseSceneKind(args->scene);
    o.motion = sim::parseMotionPreset(args->motion);
    o.degradations = sim::parseDegradations(args->degrade);
    o.imu_error_terms = sim::parseImuErrorTerms(args->imu_error_terms);
    if (!args->extrinsics_error.empty()) {
      const std::string& e = args->extrinsics_error;
      const size_t comma = e.find(',');
      char *end_deg = nullptr, *end_m = nullptr;
      if (comma != std::string::npos) {
        o.extrinsics_error_deg = std::strtod(e.c_str(), &end_deg);
        o.extrinsics_error_m = std::strtod(e.c_str() + comma + 1, &end_m);
      }
      if (comma == std::string::npos || comma == 0 || comma + 1 == e.size() ||
          end_deg != e.c_str() + comma || *end_m != '\0')
        throw std::invalid_argument("--extrinsics-error '" + e + "': expected DEG,M (e.g. 2,0.02)");
    }
    namespace fs = std::filesystem;
    const bool bag = args->format == "rosbag";
    if (bag && !rosbagSupported())
      throw std::runtime_error("--format rosbag: gvio was built without the ROS 1 bag libraries");
    const std::string final_dir = o.out_dir;
    if (bag) o.out_dir = (fs::path(final_dir) / "asl.tmp").string();
    const sim::SimSummary s = sim::simulate(o);
    if (bag) {
      // Simulate in ASL, then convert: the bag holds the same images, IMU and truth.
      RosbagWriteOptions w;
      w.compression = args->compression;
      const std::string path = (fs::path(final_dir) / "sequence.bag").string();
      convertToRosbag(o.out_dir, path, w);
      std::string readme;
      {
        std::ifstream in(fs::path(o.out_dir) / "README.md");
        readme.assign(std::istreambuf_iterator<char>(in), {});
      }
      for (size_t at; (at = readme.find("mav0/state_groundtruth_estimate0/data.csv")) != std::string::npos;)
        readme.replace(at, 41, "/odometry in sequence.bag");
      std::ofstream(fs::path(final_dir) / "README.md") << readme;
      std::ofstream(fs::path(final_dir) / "README.md", std::ios::app)
          << "\nWritten as a VIODE-style ROS 1 bag (`gvio sim --format rosbag`): sequence.bag "
             "(topics /cam0/image_raw, /cam1/image_raw [bgr8], /imu0, /odometry [ground truth], "
             "chunks " << args->compression << "), calibration in camchain.yaml and imu.yaml "
             "(Kalibr). Run: gvio run --dataset " << path << " --out OUT\n";
      // The truths the estimator is not told (time offsets, IMU errors) stay beside the bag.
      const fs::path truth = fs::path(o.out_dir) / "mav0" / "truth" / "calibration.yaml";
      if (fs::exists(truth))
        fs::copy_file(truth, fs::path(final_dir) / "truth_calibration.yaml",
                      fs::copy_options::overwrite_existing);
      fs::remove_all(o.out_dir);
      o.out_dir = path;
    }
    std::printf(
        "gvio sim: wrote %s: %d stereo frames, %zu IMU samples; %s; mean speed %.2f m/s, max "
        "angular rate %.2f rad/s; setup %.1f s, rendering %.1f s (%.1f ms per image)\n",
        o.out_dir.c_str(), s.frames, s.imu_samples, s.world.c_str(), s.motion.mean_speed,
        s.motion.max_angular_rate, s.setup_seconds, s.render_seconds,
        1e3 * s.render_seconds / std::max(1, 2 * s.frames));
    rc->value = 0;
  });
}

}  // namespace gvio::cli
