#pragma once
// Test/bench helper (gvio::testing; production targets cannot include it): a simulated
// stereo-inertial run without images. The trajectory and the IMU come from gvio/sim (C2
// spline, exact IMU with EuRoC noise); landmarks are random points
// on the walls, floor and ceiling of a room, observed through eurocRig() when in view, with
// Gaussian pixel noise (FeatureObservation.cov = sigma^2 I).
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "gvio/backend/estimator.hpp"
#include "gvio/backend/initializer.hpp"
#include "gvio/core/calibration.hpp"
#include "gvio/core/measurements.hpp"
#include "gvio/sim/imu_synth.hpp"
#include "gvio/sim/rng.hpp"
#include "gvio/sim/trajectory.hpp"

namespace gvio::backend_test {

struct SimOptions {
  sim::MotionPreset motion = sim::MotionPreset::kMedium;
  double duration_s = 30.0;
  double standstill_s = 0.0;
  uint64_t seed = 1;
  double pixel_sigma = 0.5;
  bool imu_noise_free = false;
  int max_features = 150;
  int num_landmarks = 2500;
  double outlier_fraction = 0.0;  // observations displaced by 10..30 px
  double frame_rate_hz = 20.0;
  // Kalibr's t_imu = t_cam + time_offset_s: frame k is stamped k / rate but shows the scene
  // at IMU time k / rate + time_offset_s; the right camera exposes right_delay_s later still.
  double time_offset_s = 0.0;
  double right_delay_s = 0.0;
};

struct SimRun {
  RigCalibration rig;
  sim::SplineTrajectory traj;
  sim::ImuSynthResult imu;
  std::vector<FrameObservations> frames;
  std::vector<Vec3> landmarks_w;
};

inline SimRun simulate(const SimOptions& o) {
  SimRun run;
  run.rig = eurocRig();
  const sim::Aabb box{Vec3(-2.0, -2.0, 0.8), Vec3(2.0, 2.0, 2.2)};
  run.traj = sim::makeTrajectory(o.motion, o.seed, o.duration_s, box, o.standstill_s);
  const TimeNs t_end = secToNs(o.duration_s);
  run.imu = sim::synthesizeImu(run.traj, 0, t_end + secToNs(0.05), run.rig.imu.rate_hz, run.rig.imu,
                               o.imu_noise_free, o.seed);
  sim::Rng rng = sim::Rng::derive(o.seed, 77);
  // Room [-5, 5] x [-5, 5] x [0, 3.5]: points on the six faces.
  const Vec3 lo(-5.0, -5.0, 0.0), hi(5.0, 5.0, 3.5);
  for (int i = 0; i < o.num_landmarks; ++i) {
    Vec3 p(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()), rng.uniform(lo.z(), hi.z()));
    const int face = rng.uniformInt(0, 5);
    const int axis = face / 2;
    p[axis] = (face % 2 == 0) ? lo[axis] : hi[axis];
    run.landmarks_w.push_back(p);
  }
  const StereoCalibration& st = run.rig.stereo;
  std::unordered_map<int64_t, int> track_len;
  const int num_frames = static_cast<int>(std::floor(o.duration_s * o.frame_rate_hz)) + 1;
  for (int k = 0; k < num_frames; ++k) {
    FrameObservations f;
    f.t = secToNs(k / o.frame_rate_hz);
    f.frame_index = k;
    const TimeNs t_left = f.t + secToNs(o.time_offset_s);
    const TimeNs t_right = t_left + secToNs(o.right_delay_s);
    const SE3 T_c0_w = (run.traj.at(t_left).T_w_b * st.T_b_c(0)).inverse();
    const SE3 T_c1_w = (run.traj.at(t_right).T_w_b * st.T_b_c(1)).inverse();
    std::vector<std::pair<uint64_t, FeatureObservation>> cand;
    for (size_t i = 0; i < run.landmarks_w.size(); ++i) {
      const Vec3 p0 = T_c0_w * run.landmarks_w[i];
      const Vec3 p1 = T_c1_w * run.landmarks_w[i];
      if (p0.z() < 0.3 || p0.z() > 20.0) continue;
      FeatureObservation ob;
      ob.id = static_cast<int64_t>(i);
      if (!st.camera(0).project(p0, &ob.uv_left) || !st.camera(0).inImage(ob.uv_left, 2.0))
        continue;
      ob.has_right = p1.z() > 0.3 && st.camera(1).project(p1, &ob.uv_right) &&
                     st.camera(1).inImage(ob.uv_right, 2.0);
      // Stable pseudo-random priority so the same subset persists across frames.
      cand.push_back({(i * 0x9E3779B97F4A7C15ULL) >> 20, ob});
    }
    std::sort(cand.begin(), cand.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    if (static_cast<int>(cand.size()) > o.max_features) cand.resize(o.max_features);
    std::unordered_map<int64_t, int> next_len;
    for (auto& [prio, ob] : cand) {
      const double s = o.pixel_sigma;
      ob.uv_left += s * Vec2(rng.normal(), rng.normal());
      ob.cov_left = Mat2::Identity() * s * s;
      if (ob.has_right) {
        ob.uv_right += s * Vec2(rng.normal(), rng.normal());
        ob.cov_right = Mat2::Identity() * s * s;
        ob.right_source = StereoSource::kKlt;
      }
      if (o.outlier_fraction > 0.0 && rng.uniform() < o.outlier_fraction) {
        const double a = rng.uniform(0.0, 6.283185307179586);
        ob.uv_left += rng.uniform(10.0, 30.0) * Vec2(std::cos(a), std::sin(a));
      }
      auto it = track_len.find(ob.id);
      ob.track_length = it == track_len.end() ? 1 : it->second + 1;
      next_len[ob.id] = ob.track_length;
      f.features.push_back(ob);
    }
    track_len.swap(next_len);
    run.frames.push_back(std::move(f));
  }
  return run;
}

// The true state at time t (biases from the IMU synthesis).
inline State trueState(const SimRun& run, TimeNs t) {
  const sim::KinematicState k = run.traj.at(t);
  State s;
  s.t = t;
  s.T_w_b = k.T_w_b;
  s.v_w = k.v_w;
  const double dt = 1e9 / run.rig.imu.rate_hz;
  size_t i = static_cast<size_t>(std::llround(static_cast<double>(t) / dt));
  i = std::min(i, run.imu.gyro_bias.size() - 1);
  s.b_g = run.imu.gyro_bias[i];
  s.b_a = run.imu.accel_bias[i];
  s.valid = true;
  return s;
}

// Feeds the run into the estimator (IMU up to each frame, then the frame); returns the
// states of all processed frames. `on_frame` (optional) is called after each frame.
template <typename F>
std::vector<State> runEstimator(const SimRun& run, Estimator* est, F&& on_frame,
                                int max_frames = -1) {
  std::vector<State> out;
  size_t i = 0;
  int n = 0;
  for (const auto& f : run.frames) {
    if (max_frames >= 0 && n++ >= max_frames) break;
    while (i < run.imu.samples.size() && run.imu.samples[i].t <= f.t)
      est->addImu(run.imu.samples[i++]);
    out.push_back(est->addFrame(f));
    on_frame(out.back());
  }
  return out;
}
inline std::vector<State> runEstimator(const SimRun& run, Estimator* est, int max_frames = -1) {
  return runEstimator(
      run, est, [](const State&) {}, max_frames);
}

struct AteResult {
  double rmse = 0.0, max = 0.0;
  int matched = 0;
};
// ATE of the valid states after SE(3) alignment (Horn/Umeyama, no scale).
inline AteResult ate(const SimRun& run, const std::vector<State>& states) {
  std::vector<Vec3> gt, es;
  for (const auto& s : states) {
    if (!s.valid) continue;
    gt.push_back(run.traj.at(s.t).T_w_b.translation());
    es.push_back(s.T_w_b.translation());
  }
  AteResult r;
  r.matched = static_cast<int>(gt.size());
  if (gt.size() < 3) return r;
  const SE3 T = alignPoints(gt, es, std::vector<double>(gt.size(), 1.0));
  double se = 0.0;
  for (size_t k = 0; k < gt.size(); ++k) {
    const double e = (gt[k] - T * es[k]).norm();
    se += e * e;
    r.max = std::max(r.max, e);
  }
  r.rmse = std::sqrt(se / gt.size());
  return r;
}

}  // namespace gvio::backend_test
