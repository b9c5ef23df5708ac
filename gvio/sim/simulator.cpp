#include "gvio/sim/simulator.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "gvio/io/trajectory_io.hpp"
#include "gvio/sim/imu_synth.hpp"
#include "gvio/sim/photo_texture.hpp"
#include "gvio/sim/renderer.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/truth.hpp"

namespace gvio::sim {
namespace fs = std::filesystem;
std::vector<ImuSample> readImuCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open IMU file (--imu-from)");
  std::vector<ImuSample> out;
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    ImuSample s;
    if (!(ss >> s.t >> s.gyro.x() >> s.gyro.y() >> s.gyro.z() >> s.accel.x() >> s.accel.y() >>
          s.accel.z())) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": malformed row");
    }
    out.push_back(s);
  }
  return out;
}

SE3 extrinsicsError(const SimOptions& o) {
  Rng rng = Rng::derive(o.seed, 0x65787472ULL);
  auto unit = [&rng] {
    const Vec3 v(rng.normal(), rng.normal(), rng.normal());
    return Vec3(v.normalized());
  };
  const Vec3 axis = unit(), dir = unit();
  return SE3(so3::exp(o.extrinsics_error_deg * M_PI / 180.0 * axis), o.extrinsics_error_m * dir);
}

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::ofstream openOut(const fs::path& p) {
  std::ofstream o(p);
  if (!o) throw std::runtime_error(p.string() + ": cannot write file");
  return o;
}

// Real IMU rows of <dataset>/mav0/imu0/data.csv within [t0, t1].
std::vector<ImuSample> readRealImu(const std::string& dataset, TimeNs t0, TimeNs t1) {
  fs::path p = fs::path(dataset) / "mav0" / "imu0" / "data.csv";
  if (!fs::exists(p)) p = fs::path(dataset) / "imu0" / "data.csv";
  std::vector<ImuSample> out;
  for (const ImuSample& s : readImuCsv(p.string()))
    if (s.t >= t0 && s.t <= t1) out.push_back(s);
  if (out.empty()) {
    throw std::runtime_error(p.string() + ": no IMU samples within the simulated time range (" +
                             formatTimeSec(t0) + " .. " + formatTimeSec(t1) +
                             "); use --trajectory with the same sequence's ground truth");
  }
  return out;
}

void writeImuCsv(const fs::path& p, const std::vector<ImuSample>& imu) {
  std::ofstream o = openOut(p);
  o << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
       "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  o << std::setprecision(17);
  for (const ImuSample& s : imu) {
    o << s.t << ',' << s.gyro.x() << ',' << s.gyro.y() << ',' << s.gyro.z() << ',' << s.accel.x()
      << ',' << s.accel.y() << ',' << s.accel.z() << '\n';
  }
}

void writeStaticYamls(const fs::path& mav0, const RigCalibration& rig) {
  openOut(mav0 / "body.yaml") << "%YAML:1.0\ncomment: gvio simulator (EuRoC-like MAV body)\n";
  writeEurocCameraYaml((mav0 / "cam0" / "sensor.yaml").string(), rig.stereo.camera(0),
                       rig.stereo.T_b_c(0), rig.stereo.rate_hz(), "VI-Sensor cam0 (MT9M034)");
  writeEurocCameraYaml((mav0 / "cam1" / "sensor.yaml").string(), rig.stereo.camera(1),
                       rig.stereo.T_b_c(1), rig.stereo.rate_hz(), "VI-Sensor cam1 (MT9M034)");
  writeEurocImuYaml((mav0 / "imu0" / "sensor.yaml").string(), rig.imu);
  openOut(mav0 / "state_groundtruth_estimate0" / "sensor.yaml")
      << "%YAML:1.0\n# General sensor definitions.\nsensor_type: visual-inertial\n"
         "comment: The simulator's exact state (pose, velocity, biases) at the IMU times.\n\n"
         "# Sensor extrinsics wrt. the body-frame. This is the transformation of the\n"
         "# tracking prima to the body frame.\nT_BS:\n  cols: 4\n  rows: 4\n"
         "  data: [1.0, 0.0, 0.0, 0.0,\n         0.0, 1.0, 0.0, 0.0,\n"
         "         0.0, 0.0, 1.0, 0.0,\n         0.0, 0.0, 0.0, 1.0]\n";
}

void writeReadme(const fs::path& dir, const SimOptions& o, const World& world,
                 const TrajectoryStats& st, int frames, size_t imu, const RigCalibration& rig) {
  std::ofstream r = openOut(dir / "README.md");
  r << "# gvio simulated sequence\n\n"
    << "| | |\n|---|---|\n"
    << "| seed | " << o.seed << " |\n"
    << "| world | " << world.description << " |\n"
    << "| motion | "
    << (o.trajectory_file.empty() ? toString(o.motion) : "recorded: " + o.trajectory_file)
    << " (mean speed " << st.mean_speed << " m/s, max " << st.max_speed << " m/s, max angular rate "
    << st.max_angular_rate << " rad/s, length " << st.length << " m) |\n"
    << "| standstill | " << (o.trajectory_file.empty() ? o.standstill_s : 0.0) << " s |\n"
    << "| duration | " << o.duration_s << " s, " << frames << " stereo frames at "
    << o.camera_rate_hz << " Hz, " << imu << " IMU samples at " << o.imu_rate_hz << " Hz |\n"
    << "| IMU | "
    << (o.imu_from.empty() ? "synthesized from the trajectory" : "real, from " + o.imu_from)
    << (o.noise_free ? ", noise-free" : ", ADIS16448 noise densities (imu0/sensor.yaml)") << " |\n"
    << "| images | " << (o.noise_free ? "noise-free" : "shot + read noise") << ", " << o.supersample
    << "x" << o.supersample << " supersampling |\n"
    << "| degradations | " << toString(o.degradations) << " |\n"
    << "| textures | " << (o.textures_dir.empty() ? "procedural" : "photos from " + o.textures_dir)
    << " |\n"
    << "| calibration | EuRoC MAV rig (cam0/cam1/imu0 sensor.yaml), baseline "
    << rig.stereo.baseline() << " m |\n"
    << "| camera-IMU time offset | " << o.time_offset_s
    << " s (t_imu = t_cam + offset, Kalibr's timeshift_cam_imu; not in sensor.yaml) |\n"
    << "| cam1 trigger offset | " << o.trigger_offset_s
    << " s (cam1 exposes this much after cam0, stamped as cam0) |\n"
    << "| extrinsics error | " << o.extrinsics_error_deg << " deg, " << o.extrinsics_error_m
    << " m (cam0/cam1 sensor.yaml T_BS; true values in mav0/truth/calibration.yaml) |\n"
    << "| IMU errors | level " << o.imu_error_level << " (" << toString(o.imu_error_terms)
    << "; values in mav0/truth/calibration.yaml) |\n"
    << "| truth | " << (o.truth ? "mav0/truth/depth/<ns>.bin (cam0 z, GVD1 format)" : "no")
    << " |\n\nGround truth: mav0/state_groundtruth_estimate0/data.csv (body = IMU frame, "
       "gravity -9.81 m/s^2 along world z).\n";
}

// Everything one frame needs (shared, read-only, by the worker threads).
struct FrameContext {
  const SimOptions& o;
  const SplineTrajectory& traj;
  const DegradationModel& deg;
  const Renderer& renderer;
  const RigCalibration& rig;
  fs::path mav0;
  TimeNs t0, frame_step;
  TimeNs stamp_shift;  // stamp = true exposure time - stamp_shift (--time-offset)
  double trigger_s;    // cam1 exposes this much after cam0 (--trigger-offset)
  bool masks;
};

// Renders, degrades and writes stereo frame k (and its truth). Throws on write errors.
void writeFrame(const FrameContext& x, int k) {
  const SimOptions& o = x.o;
  const auto& traj = x.traj;
  const auto& deg = x.deg;
  const auto& renderer = x.renderer;
  const auto& rig = x.rig;
  const fs::path& mav0 = x.mav0;
  const TimeNs t0 = x.t0, frame_step = x.frame_step;
  const bool masks = x.masks;
  const int w = rig.stereo.camera(0).width(), h = rig.stereo.camera(0).height();
  const std::vector<int> png =
      o.png_compression < 0 ? std::vector<int>{}
                            : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, o.png_compression};
  cv::Mat rad, acc, depth, img;
  const TimeNs t_ns = t0 + k * frame_step;  // cam0's true exposure time (IMU clock)
  const double t = traj.toSec(t_ns);
  const std::string name = std::to_string(t_ns - x.stamp_shift);
  for (int c = 0; c < 2; ++c) {
    const double tc = c == 1 ? t + x.trigger_s : t;  // this camera's true exposure time
    FrameScene scene;
    scene.texture_contrast = deg.textureContrast(tc);
    const SpecularLights lights = deg.specularLights(tc, traj.pose(tc).translation());
    scene.specular = &lights;
    scene.specular_gain = static_cast<float>(deg.weight("specular", tc));
    const std::vector<double> offsets = deg.exposureOffsets(tc);
    acc = cv::Mat::zeros(h, w, CV_32F);
    for (double dt : offsets) {  // motion blur: average over the exposure
      const std::vector<Box> bodies = deg.dynamicBodies(tc + dt);
      scene.dynamic = &bodies;
      const bool want_depth = c == 0 && o.truth && dt == offsets[offsets.size() / 2];
      renderer.render(c, traj.pose(tc + dt) * rig.stereo.T_b_c(c), scene, &rad,
                      want_depth ? &depth : nullptr);
      acc += rad;
    }
    acc /= static_cast<double>(offsets.size());
    deg.finishImage(c, k, tc, acc, &img);
    const fs::path p = mav0 / ("cam" + std::to_string(c)) / "data" / (name + ".png");
    if (!cv::imwrite(p.string(), img, png)) throw std::runtime_error(p.string() + ": write failed");
  }
  if (o.truth) {
    if (deg.exposureOffsets(t).size() % 2 == 0) {  // no sub-render exactly at t
      FrameScene s0;
      s0.texture_contrast = deg.textureContrast(t);
      const std::vector<Box> bodies = deg.dynamicBodies(t);
      s0.dynamic = &bodies;
      renderer.render(0, traj.pose(t) * rig.stereo.T_b_c(0), s0, &rad, &depth);
    }
    writeDepthImage((mav0 / "truth" / "depth" / (name + ".bin")).string(), depth);
    if (masks) {
      // Pixels whose depth changes when the moving bodies are removed.
      cv::Mat still_rad, still_depth;
      renderer.render(0, traj.pose(t) * rig.stereo.T_b_c(0), FrameScene{}, &still_rad,
                      &still_depth);
      cv::Mat mask = cv::abs(still_depth - depth) > 1e-4f;
      cv::imwrite((mav0 / "truth" / "dynamic" / (name + ".png")).string(), mask, png);
    }
  }
}

// Renders and writes the frames with the given exposure indexes on `threads` workers (one
// frame each at a time; per-frame noise streams make the bytes independent of the scheduling).
void renderFrames(const FrameContext& ctx, const std::vector<int>& frames, int threads) {
  const int n = static_cast<int>(frames.size());
  std::atomic<int> next{0};
  std::mutex err_mu;
  std::string error;
  auto worker = [&] {
    for (int i = next++; i < n; i = next++) {
      try {
        writeFrame(ctx, frames[i]);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(err_mu);
        if (error.empty()) error = e.what();
        next = n;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < std::max(1, threads); ++i) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  if (!error.empty()) throw std::runtime_error(error);
}

// The output folders; true when dynamic masks are written.
bool makeFolders(const fs::path& mav0, const SimOptions& o) {
  for (const char* sub : {"cam0/data", "cam1/data", "imu0", "state_groundtruth_estimate0"})
    fs::create_directories(mav0 / sub);
  if (o.truth) fs::create_directories(mav0 / "truth" / "depth");
  bool masks = false;
  for (const Degradation& d : o.degradations) masks |= o.truth && d.name == "dynamic";
  if (masks) fs::create_directories(mav0 / "truth" / "dynamic");
  return masks;
}

// The recorded (fitted) or generated trajectory; *duration shrinks to what a recording covers.
SplineTrajectory makeMotion(const SimOptions& o, double* duration) {
  if (!o.trajectory_file.empty()) {
    SplineTrajectory traj = fitTrajectory(readTrajectory(o.trajectory_file), o.duration_s + 0.5);
    *duration = std::min(o.duration_s, traj.endSec() - 0.05);
    if (*duration <= 0.1) throw std::runtime_error(o.trajectory_file + ": trajectory too short");
    return traj;
  }
  SplineTrajectory traj =
      makeTrajectory(o.motion, o.seed, *duration, sceneFlightBox(o.scene, o.seed), o.standstill_s);
  traj.setOrigin(o.start_ns);
  return traj;
}

// Exposure indexes k (true time t0 + k step, every step within [t0, t_end]) whose stamp
// t0 + k step - shift also lies within the IMU's range [t0, t_end].
std::vector<int> stampedExposures(const SimOptions& o, TimeNs t0, TimeNs t_end, TimeNs step,
                                  TimeNs shift) {
  const int n = static_cast<int>(std::floor(nsToSec(t_end - t0) * o.camera_rate_hz)) + 1;
  std::vector<int> frames;
  for (int k = 0; k < n; ++k) {
    const TimeNs stamp = t0 + k * step - shift;
    if (stamp >= t0 && stamp <= t_end) frames.push_back(k);
  }
  if (frames.empty()) throw std::invalid_argument("--time-offset: leaves no frame in the sequence");
  return frames;
}

void checkTimingOptions(const SimOptions& o) {
  if (!(std::abs(o.time_offset_s) <= 1.0))
    throw std::invalid_argument("--time-offset: must be within [-1, 1] s");
  if (!(std::abs(o.trigger_offset_s) <= 0.1))
    throw std::invalid_argument("--trigger-offset: must be within [-0.1, 0.1] s");
  if (!(o.imu_error_level >= 0.0 && o.imu_error_level <= 1.0))
    throw std::invalid_argument("--imu-errors: level must be in [0, 1]");
  if (!(o.extrinsics_error_deg >= 0.0 && o.extrinsics_error_deg <= 30.0 &&
        o.extrinsics_error_m >= 0.0 && o.extrinsics_error_m <= 1.0))
    throw std::invalid_argument("--extrinsics-error: DEG in [0, 30], M in [0, 1]");
  if (o.imu_error_level > 0.0 && !o.imu_from.empty())
    throw std::invalid_argument("--imu-errors: not with --imu-from (the real IMU is used)");
}

// What the estimator is not told (sensor.yaml stays nominal): mav0/truth/calibration.yaml.
// The calibration written to sensor.yaml (the true rig, or with --extrinsics-error).
RigCalibration toldRig(const RigCalibration& rig, const SimOptions& o) {
  const SE3 dT = extrinsicsError(o);
  RigCalibration told = rig;
  told.stereo =
      StereoCalibration(rig.stereo.cameraPtr(0), rig.stereo.cameraPtr(1), dT * rig.stereo.T_b_c(0),
                        dT * rig.stereo.T_b_c(1), rig.stereo.rate_hz());
  return told;
}

void writeMatrix(std::ostream& y, const char* key, const SE3& T) {
  const Mat4 m = T.matrix();
  y << key << ": [";
  for (int i = 0; i < 16; ++i) y << (i ? ", " : "") << m(i / 4, i % 4);
  y << "]\n";
}

void writeTruthCalibration(const fs::path& mav0, const SimOptions& o, const ImuErrors& errors,
                           const StereoCalibration& rig) {
  fs::create_directories(mav0 / "truth");
  std::ofstream y = openOut(mav0 / "truth" / "calibration.yaml");
  y << std::setprecision(12)
    << "# gvio sim: the true timing and IMU errors of this sequence. The estimator's inputs\n"
       "# (cam0/cam1/imu0 sensor.yaml) hold the nominal calibration only.\n"
       "# Kalibr's convention: t_imu = t_cam + timeshift_cam_imu (seconds).\n"
    << "timeshift_cam_imu: " << o.time_offset_s << "\n"
    << "# cam1 exposes this many seconds after cam0; both carry cam0's stamp.\n"
    << "trigger_offset_cam1: " << o.trigger_offset_s << "\n"
    << "# The true camera-to-body transforms (row-major 4x4); sensor.yaml holds\n"
    << "# extrinsics_error_T * T_BS_true (rotation extrinsics_error_deg, translation _m).\n"
    << "extrinsics_error_deg: " << o.extrinsics_error_deg << "\n"
    << "extrinsics_error_m: " << o.extrinsics_error_m << "\n";
  y << std::setprecision(17);
  writeMatrix(y, "extrinsics_error_T", extrinsicsError(o));
  writeMatrix(y, "T_BS_cam0_true", rig.T_b_c(0));
  writeMatrix(y, "T_BS_cam1_true", rig.T_b_c(1));
  y << errors.yaml();
}

// Positions along the trajectory every 50 ms (past its end by 0.3 s), for keeping objects clear.
std::vector<Vec3> samplePath(const SplineTrajectory& traj, double duration) {
  std::vector<Vec3> path;
  for (double t = 0.0; t <= duration + 0.3; t += 0.05) path.push_back(traj.pose(t).translation());
  return path;
}

// cam0/cam1 data.csv: the stamp and image file name of each written frame.
void writeFrameIndexes(const fs::path& mav0, const std::vector<int>& frames, TimeNs t0,
                       TimeNs frame_step, TimeNs shift) {
  for (int c = 0; c < 2; ++c) {
    std::ofstream csv = openOut(mav0 / ("cam" + std::to_string(c)) / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int k : frames) {
      const std::string name = std::to_string(t0 + k * frame_step - shift);
      csv << name << ',' << name << ".png\n";
    }
  }
}

}  // namespace

SimSummary simulate(const SimOptions& o) {
  const auto t_setup = std::chrono::steady_clock::now();
  if (o.out_dir.empty()) throw std::invalid_argument("simulate: no output folder");
  if (!(o.duration_s > 0.0)) throw std::invalid_argument("simulate: duration must be > 0");
  checkTimingOptions(o);
  const RigCalibration rig = eurocRig();
  const bool recorded = !o.trajectory_file.empty();

  // 1. Motion, then a world that keeps objects off the path.
  double duration = o.duration_s;
  const SplineTrajectory traj = makeMotion(o, &duration);
  const std::vector<Vec3> path = samplePath(traj, duration);
  WorldOptions wo;
  wo.texel_m = o.texel_m;
  wo.fit_to_path = recorded;
  World world = makeWorld(o.scene, o.seed, path, wo);
  if (!o.textures_dir.empty()) applyPhotoTextures(&world, o.textures_dir, o.seed);
  const int w = rig.stereo.camera(0).width(), h = rig.stereo.camera(0).height();
  SensorNoise noise;
  noise.noise_free = o.noise_free;
  DegradationModel deg(o.degradations, o.seed, traj, rig.stereo.T_b_c(0), duration, w, h, noise,
                       &world);
  world.finalize();
  const Renderer renderer(world, rig.stereo, o.supersample);

  // 2. IMU and ground truth at 200 Hz.
  const TimeNs t0 = traj.origin();
  const TimeNs t_end = t0 + secToNs(duration);
  const ImuErrors imu_errors =
      makeImuErrors(o.imu_error_level, o.imu_error_terms, o.seed, t0, t_end);
  ImuSynthOptions imu_options;
  imu_options.errors = imu_errors.any() ? &imu_errors : nullptr;
  ImuSynthResult imu =
      synthesizeImu(traj, t0, t_end, o.imu_rate_hz, rig.imu, o.noise_free, o.seed, imu_options);
  std::vector<GroundTruthState> gt = groundTruthStates(traj, imu);
  if (!o.imu_from.empty()) {
    imu.samples = readRealImu(o.imu_from, t0, t_end);
    for (GroundTruthState& g : gt) g.b_g = g.b_a = Vec3::Zero();  // unknown for real data
  }

  const fs::path dir(o.out_dir), mav0 = dir / "mav0";
  const bool masks = makeFolders(mav0, o);

  SimSummary sum;
  sum.world = world.description;
  sum.motion = trajectoryStats(traj, recorded ? 0.0 : std::min(o.standstill_s, duration), duration);
  sum.setup_seconds = secondsSince(t_setup);

  // 3. Frames: exposures every frame_step from t0 (true time); stamped exposure - offset, and
  // only those whose stamp lies within the IMU's time range are written.
  const TimeNs frame_step = static_cast<TimeNs>(std::llround(1e9 / o.camera_rate_hz));
  const TimeNs shift = secToNs(o.time_offset_s);
  const std::vector<int> frames = stampedExposures(o, t0, t_end, frame_step, shift);
  const int n_frames = static_cast<int>(frames.size());
  // The exposure loops run over every exposure index up to the last one written, in order,
  // sequentially before the frames are rendered.
  std::vector<double> frame_times(static_cast<size_t>(frames.back()) + 1);
  for (int k = 0; k <= frames.back(); ++k)
    frame_times[static_cast<size_t>(k)] = traj.toSec(t0 + k * frame_step);
  deg.runAutoExposure(renderer, traj, rig.stereo, frame_times);
  const auto t_render = std::chrono::steady_clock::now();
  const FrameContext ctx{o,  traj,       deg,   renderer,           rig,  mav0,
                         t0, frame_step, shift, o.trigger_offset_s, masks};
  renderFrames(ctx, frames, o.threads);
  sum.render_seconds = secondsSince(t_render);

  // 4. Indexes and calibration last.
  writeFrameIndexes(mav0, frames, t0, frame_step, shift);
  writeImuCsv(mav0 / "imu0" / "data.csv", imu.samples);
  writeEurocGroundTruth((mav0 / "state_groundtruth_estimate0" / "data.csv").string(), gt);
  writeStaticYamls(mav0, toldRig(rig, o));
  writeTruthCalibration(mav0, o, imu_errors, rig.stereo);
  sum.frames = n_frames;
  sum.imu_samples = imu.samples.size();
  writeReadme(dir, o, world, sum.motion, n_frames, imu.samples.size(), rig);
  return sum;
}

}  // namespace gvio::sim
