// Back-end replay: the estimator alone on recorded front-end output, so back-end changes can
// be timed (thread CPU time, per frame) and scored (ATE) without re-running the front-end.
//
//   build-be/bin/bench_backend_replay --dataset DIR --cache FILE [--preset YAML] [--set key=value]
//                                     [--states FILE]
// (run from the repository root: the preset defaults to configs/sim.yaml)
// --states writes one line per frame: t[s] status p_w(3) v_w(3) |v| b_g(3) b_a(3) static (zero-velocity test)
// (the estimator's output state, also before initialization: then status "uninitialized").
//
// The first call with a missing FILE runs front-end + estimator sequentially, as the pipeline
// does (gyro prior from the estimator's bias), and records every frame's FrameObservations
// and the IMU samples before it; later calls replay FILE through a fresh Estimator only.
// Prints per-frame CPU/wall of addFrame, the back-end timers, window sizes and ATE (SE3).
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "gvio/backend/estimator.hpp"
#include "gvio/core/memory.hpp"
#include "gvio/eval/ate.hpp"
#include "gvio/frontend/frontend.hpp"
#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/pipeline/system_config.hpp"

namespace {

using namespace gvio;

struct Item {
  std::vector<ImuSample> imu;
  FrameObservations obs;
};

template <class T>
void put(std::FILE* f, const T& v) {
  std::fwrite(&v, sizeof(T), 1, f);
}
template <class T>
void get(std::FILE* f, T* v) {
  if (std::fread(v, sizeof(T), 1, f) != 1) throw std::runtime_error("cache truncated");
}

void putVec(std::FILE* f, const double* p, int n) { std::fwrite(p, sizeof(double), n, f); }
void getVec(std::FILE* f, double* p, int n) {
  if (std::fread(p, sizeof(double), n, f) != size_t(n)) throw std::runtime_error("truncated");
}

void writeCache(const std::string& path, const std::vector<Item>& items) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  put<uint64_t>(f, 0x6776696f72706c31ULL);
  put<uint64_t>(f, items.size());
  for (const auto& it : items) {
    put<uint64_t>(f, it.imu.size());
    for (const auto& s : it.imu) {
      put(f, s.t);
      putVec(f, s.gyro.data(), 3);
      putVec(f, s.accel.data(), 3);
    }
    put(f, it.obs.t);
    put(f, it.obs.frame_index);
    put<uint64_t>(f, it.obs.features.size());
    for (const auto& o : it.obs.features) {
      put(f, o.id);
      put(f, o.track_length);
      putVec(f, o.uv_left.data(), 2);
      putVec(f, o.cov_left.data(), 4);
      put<uint8_t>(f, o.has_right);
      putVec(f, o.uv_right.data(), 2);
      putVec(f, o.cov_right.data(), 4);
      put(f, o.right_source);
      put(f, o.uncertainty);
    }
  }
  std::fclose(f);
}

std::vector<Item> readCache(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot read " + path);
  uint64_t magic = 0, n = 0;
  get(f, &magic);
  if (magic != 0x6776696f72706c31ULL) throw std::runtime_error("not a replay cache: " + path);
  get(f, &n);
  std::vector<Item> items(n);
  for (auto& it : items) {
    uint64_t ni = 0;
    get(f, &ni);
    it.imu.resize(ni);
    for (auto& s : it.imu) {
      get(f, &s.t);
      getVec(f, s.gyro.data(), 3);
      getVec(f, s.accel.data(), 3);
    }
    get(f, &it.obs.t);
    get(f, &it.obs.frame_index);
    uint64_t nf = 0;
    get(f, &nf);
    it.obs.features.resize(nf);
    for (auto& o : it.obs.features) {
      get(f, &o.id);
      get(f, &o.track_length);
      getVec(f, o.uv_left.data(), 2);
      getVec(f, o.cov_left.data(), 4);
      uint8_t hr = 0;
      get(f, &hr);
      o.has_right = hr != 0;
      getVec(f, o.uv_right.data(), 2);
      getVec(f, o.cov_right.data(), 4);
      get(f, &o.right_source);
      get(f, &o.uncertainty);
    }
  }
  std::fclose(f);
  return items;
}

// Gyro-integrated rotation prior, as gvio/pipeline/runner.cpp computes it.
std::optional<Mat3> gyroPrior(const std::vector<ImuSample>& imu, TimeNs t0, TimeNs t1,
                              const Vec3& b_g, const SE3& T_b_c0) {
  if (imu.empty() || t1 <= t0) return std::nullopt;
  Mat3 R = Mat3::Identity();
  TimeNs t = t0;
  for (size_t i = 0; i < imu.size() && t < t1; ++i) {
    const TimeNs t_next = (i + 1 < imu.size()) ? std::min(imu[i + 1].t, t1) : t1;
    if (t_next <= t) continue;
    R = R * so3::exp((imu[i].gyro - b_g) * nsToSec(t_next - t));
    t = t_next;
  }
  const Mat3 R_b_c = T_b_c0.rotation();
  return Mat3(R_b_c.transpose() * R.transpose() * R_b_c);
}

double threadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
  gvio::keepFreedMemoryForReuse();
  std::string dataset, cache, preset, states_path;
  std::vector<std::string> sets;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--dataset") dataset = val();
    else if (a == "--cache") cache = val();
    else if (a == "--preset") preset = val();
    else if (a == "--set") sets.push_back(val());
    else if (a == "--states") states_path = val();
    else {
      std::fprintf(stderr, "usage: %s --dataset DIR --cache FILE [--preset YAML] [--set k=v] "
                   "[--states FILE]\n",
                   argv[0]);
      return 2;
    }
  }
  if (dataset.empty() || cache.empty()) {
    std::fprintf(stderr, "--dataset and --cache are required\n");
    return 2;
  }
  if (preset.empty()) {
    if (std::filesystem::exists("configs/sim.yaml")) preset = "configs/sim.yaml";  // from the repo root
  }
  SystemConfig cfg;
  loadSystemConfig(&cfg, preset, sets);
  EurocReader reader(dataset);
  const RigCalibration rig = reader.calibration();

  std::vector<Item> items;
  if (!std::filesystem::exists(cache)) {
    std::printf("recording front-end output of %s into %s ...\n", dataset.c_str(), cache.c_str());
    std::fflush(stdout);
    Frontend fe(cfg.frontend, rig.stereo);
    Estimator est(rig, cfg.backend);
    Item pending;
    std::vector<ImuSample> since;
    TimeNs prev_t = -1;
    DatasetEvent ev;
    while (reader.next(&ev)) {
      if (ev.type == DatasetEvent::Type::kImu) {
        pending.imu.push_back(ev.imu);
        since.push_back(ev.imu);
        est.addImu(ev.imu);
        continue;
      }
      std::optional<Mat3> prior;
      if (prev_t >= 0)
        prior = gyroPrior(since, prev_t, ev.frame.t, est.latestState().b_g, rig.stereo.T_b_c(0));
      pending.obs = fe.process(ev.frame, prior);
      est.addFrame(pending.obs);
      prev_t = ev.frame.t;
      since.clear();
      items.push_back(std::move(pending));
      pending = Item{};
    }
    writeCache(cache, items);
  } else {
    items = readCache(cache);
  }

  Estimator est(rig, cfg.backend);
  std::FILE* states = states_path.empty() ? nullptr : std::fopen(states_path.c_str(), "w");
  if (!states_path.empty() && !states) throw std::runtime_error("cannot write " + states_path);
  if (states)
    std::fprintf(states, "# t status px py pz vx vy vz speed bgx bgy bgz bax bay baz static\n");
  std::vector<StampedPose> traj;
  std::vector<double> cpu_ms, wall_ms;
  double landmarks = 0, vis = 0, iters = 0, feats = 0;
  long n_stats = 0, resets = 0;
  for (const auto& it : items) {
    for (const auto& s : it.imu) est.addImu(s);
    const double c0 = threadCpuMs();
    const auto w0 = std::chrono::steady_clock::now();
    const State s = est.addFrame(it.obs);
    const double c1 = threadCpuMs();
    const auto w1 = std::chrono::steady_clock::now();
    const bool tracking = est.status() == EstimatorStatus::kTracking;
    if (est.initialized() && tracking) {
      cpu_ms.push_back(c1 - c0);
      wall_ms.push_back(std::chrono::duration<double, std::milli>(w1 - w0).count());
      landmarks += est.stats().num_landmarks;
      vis += est.stats().num_visual_factors;
      iters += est.stats().last_iterations;
      feats += it.obs.features.size();
      ++n_stats;
    }
    if (s.valid && tracking) traj.push_back({s.t, s.T_w_b});
    if (states) {
      const Vec3 p = s.T_w_b.translation();
      std::fprintf(states, "%.9f %s %.5f %.5f %.5f %.5f %.5f %.5f %.5f %.6f %.6f %.6f %.5f %.5f %.5f %d\n",
                   nsToSec(s.t), toString(est.status()), p.x(), p.y(), p.z(), s.v_w.x(), s.v_w.y(),
                   s.v_w.z(), s.v_w.norm(), s.b_g.x(), s.b_g.y(), s.b_g.z(), s.b_a.x(), s.b_a.y(),
                   s.b_a.z(), int(est.stats().last_static));
    }
    if (est.status() == EstimatorStatus::kLost || est.status() == EstimatorStatus::kDiverged) {
      est.reset();
      ++resets;
    }
  }
  if (states) std::fclose(states);
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / v.size();
  };
  std::vector<double> sorted = cpu_ms;
  std::sort(sorted.begin(), sorted.end());
  const double p95 = sorted.empty() ? 0.0 : sorted[size_t(0.95 * (sorted.size() - 1))];
  std::printf("frames %zu  tracked %zu  resets %ld\n", items.size(), cpu_ms.size(), resets);
  std::printf("addFrame per tracked frame: cpu %.2f ms (p95 %.2f, max %.2f)  wall %.2f ms\n",
              mean(cpu_ms), p95, sorted.empty() ? 0.0 : sorted.back(), mean(wall_ms));
  if (n_stats)
    std::printf("window: features/frame %.0f  landmarks %.0f  visual factors %.0f  LM iters %.2f\n",
                feats / n_stats, landmarks / n_stats, vis / n_stats, iters / n_stats);
  for (const auto& [name, t] : est.timers().snapshot())
    std::printf("  timer %-22s mean %8.3f ms  count %ld\n", name.c_str(), t.mean_ms, t.count);
  const auto st = est.stats();
  std::printf("prior dim %d rank %d, outliers %ld, landmarks dropped %ld, marg %ld\n",
              st.prior_dim, st.prior_rank, st.outliers_dropped, st.landmarks_dropped,
              st.marginalizations);
  std::printf("static frames %ld (last segment), static-speed violations %ld, max static speed "
              "%.3f m/s\n", st.static_frames, st.static_speed_violations, st.max_static_speed);
  if (auto gt = reader.groundTruthPath()) {
    try {
      const AteResult ate = evaluateAte(readTrajectory(*gt), traj);
      std::printf("ATE rmse %.4f m  max %.4f m  (%zu poses)\n", ate.trans_m.rmse, ate.trans_m.max,
                  ate.matched);
    } catch (const std::exception& e) {
      std::printf("ATE: %s\n", e.what());
    }
  }
  return 0;
}
