#pragma once
// `gvio sim`: writes a synthetic stereo-inertial dataset in EuRoC's ASL layout
//   DIR/README.md                                 what was simulated (seed, world, motion...)
//   DIR/mav0/body.yaml
//   DIR/mav0/cam{0,1}/data.csv, data/<ns>.png, sensor.yaml
//   DIR/mav0/imu0/data.csv, sensor.yaml
//   DIR/mav0/state_groundtruth_estimate0/data.csv, sensor.yaml   (200 Hz, with biases)
//   DIR/mav0/truth/depth/<ns>.bin                 (--truth; format in truth.hpp)
//   DIR/mav0/truth/dynamic/<ns>.png               (--truth with `dynamic`: 255 = moving body)
//   DIR/mav0/truth/calibration.yaml               true time offsets, extrinsics, IMU errors
#include <cstdint>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/io/dataset.hpp"
#include "gvio/sim/degradations.hpp"
#include "gvio/sim/imu_errors.hpp"
#include "gvio/sim/trajectory.hpp"
#include "gvio/sim/world.hpp"

namespace gvio::sim {

struct SimOptions {
  std::string out_dir;
  uint64_t seed = 1;
  double duration_s = 30.0;
  SceneKind scene = SceneKind::kRoom;
  MotionPreset motion = MotionPreset::kMedium;
  std::string trajectory_file;  // TUM or EuRoC GT CSV: render along it instead
  std::string imu_from;         // dataset folder (or its mav0): copy its real IMU instead
  std::string textures_dir;     // photos (PNG/JPEG) mapped onto the surfaces (photo_texture.hpp)
  std::vector<Degradation> degradations;
  bool noise_free = false;
  bool truth = false;
  double standstill_s = 2.0;
  int threads = 2;
  int supersample = 2;
  double texel_m = 0.01;
  TimeNs start_ns = 1403715273262142976LL;  // EuRoC V1_01's first stamp
  double camera_rate_hz = 20.0;
  double imu_rate_hz = 200.0;
  // PNG encoding of the images. -1: OpenCV's fast path (SUB filter, zlib level 1, RLE), which
  // decodes in ~2.7 ms a 752x480 image here; 0-9: that zlib level with libpng's adaptive
  // filters (mostly Paeth), ~4.5 ms at level 1. EuRoC's own files (stored, Paeth/Average)
  // decode in ~1.9 ms.
  int png_compression = -1;
  // Camera-IMU time offset (s) in Kalibr's convention t_imu = t_cam + time_offset_s: the image
  // exposed at true time t (IMU and ground-truth clock) is stamped t - time_offset_s. Only the
  // README and mav0/truth/calibration.yaml record it, not the sensor.yaml files.
  double time_offset_s = 0.0;
  // cam1 exposes trigger_offset_s (s) after cam0; both images carry cam0's stamp.
  double trigger_offset_s = 0.0;
  // Deterministic IMU errors (imu_errors.hpp), level in [0, 1]; 0: the ideal sensor model.
  double imu_error_level = 0.0;
  ImuErrorTerms imu_error_terms;
  // Camera-IMU extrinsics error (--extrinsics-error DEG,M): cam0/cam1 sensor.yaml get
  // T_BS = dT * T_b_c with dT a rotation of extrinsics_error_deg about a random axis and a
  // translation of extrinsics_error_m in a random direction (the left-right extrinsics stay
  // exact). Images are rendered with the true rig (mav0/truth/calibration.yaml).
  double extrinsics_error_deg = 0.0;
  double extrinsics_error_m = 0.0;
};

// The perturbation dT of SimOptions::extrinsics_error_* for a seed (identity when both are 0).
SE3 extrinsicsError(const SimOptions& options);

struct SimSummary {
  int frames = 0;
  size_t imu_samples = 0;
  double setup_seconds = 0.0;   // trajectory, world, textures, ray tables
  double render_seconds = 0.0;  // rendering + writing all images
  std::string world;
  TrajectoryStats motion;
};

// Every row of an EuRoC imu0/data.csv (t ns, gyro rad/s, accel m/s^2), as --imu-from reads
// it. Throws std::runtime_error naming the file (and line) when unreadable or malformed.
std::vector<ImuSample> readImuCsv(const std::string& path);

// Throws std::runtime_error (naming the file) on unreadable input or unwritable output. The
// CSV indexes are written last, so an interrupted run does not look like a whole dataset.
SimSummary simulate(const SimOptions& options);

}  // namespace gvio::sim
