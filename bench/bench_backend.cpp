// Time per frame of the back-end's window solve (25 states: 6 recent + 19 keyframes, ~150
// landmarks) on simulated stereo observations; one core. Target: < 20 ms per frame.
//   build/bin/bench_backend [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include "gvio_testing/backend_sim.hpp"
#include "gvio/backend/estimator.hpp"

namespace {

using gvio::backend_test::SimOptions;
using gvio::backend_test::SimRun;

const SimRun& benchRun() {
  static const SimRun run = [] {
    SimOptions o;
    o.duration_s = 40.0;
    o.seed = 5;
    o.max_features = 100;  // ~150 landmarks alive in a 25-state window
    return gvio::backend_test::simulate(o);
  }();
  return run;
}

void runFrames(benchmark::State& state, const std::string& linear_solver, int max_iterations,
               const std::string& dense_backend = "eigen", const std::string& engine = "ceres") {
  const SimRun& run = benchRun();
  gvio::BackendConfig cfg;
  cfg.dense_backend = dense_backend;
  cfg.linear_solver = linear_solver;
  cfg.solver_engine = engine;
  cfg.max_iterations = max_iterations;
  cfg.max_solver_time_s = 10.0;  // iteration-limited, so the work per frame is load-independent
  gvio::Estimator est(run.rig, cfg);
  size_t imu_i = 0, frame_i = 0;
  auto step = [&]() {
    const auto& f = run.frames[frame_i++];
    while (imu_i < run.imu.samples.size() && run.imu.samples[imu_i].t <= f.t)
      est.addImu(run.imu.samples[imu_i++]);
    est.addFrame(f);
  };
  // Fill the window (not timed): until 25 states are held.
  while (frame_i < run.frames.size() && est.stats().num_states < 25) step();
  double states = 0, landmarks = 0, factors = 0, iterations = 0;
  long n = 0;
  for (auto _ : state) {
    if (frame_i >= run.frames.size()) {
      state.SkipWithError("simulated run too short");
      break;
    }
    step();
    states += est.stats().num_states;
    landmarks += est.stats().num_landmarks;
    factors += est.stats().num_visual_factors;
    iterations += est.stats().last_iterations;
    ++n;
  }
  if (n > 0) {
    state.counters["states"] = states / n;
    state.counters["landmarks"] = landmarks / n;
    state.counters["visual_factors"] = factors / n;
    state.counters["lm_iterations"] = iterations / n;
  }
  const auto t = est.timers().snapshot();
  state.counters["optimization_ms"] = t.count("optimization") ? t.at("optimization").mean_ms : 0;
  state.counters["schur_linear_ms"] =
      t.count("landmark_elimination") ? t.at("landmark_elimination").mean_ms : 0;
  state.counters["marginalization_ms"] =
      t.count("marginalization") ? t.at("marginalization").mean_ms : 0;
}

// Argument: the Levenberg-Marquardt iteration limit (the default config uses 8).
void BM_WindowFrameDenseSchur(benchmark::State& state) {
  runFrames(state, "dense_schur", static_cast<int>(state.range(0)));
}
void BM_WindowFrameDenseSchurLapack(benchmark::State& state) {
  runFrames(state, "dense_schur", static_cast<int>(state.range(0)), "lapack");
}
void BM_WindowFrameSparseSchur(benchmark::State& state) {
  runFrames(state, "sparse_schur", static_cast<int>(state.range(0)));
}

// The own structure-exploiting solver (backend.solver.engine = gvio).
void BM_WindowFrameGvioEngine(benchmark::State& state) {
  runFrames(state, "dense_schur", static_cast<int>(state.range(0)), "eigen", "gvio");
}

BENCHMARK(BM_WindowFrameGvioEngine)->Arg(8)->Iterations(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WindowFrameDenseSchur)->Arg(8)->Arg(4)->Iterations(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WindowFrameDenseSchurLapack)->Arg(8)->Iterations(300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WindowFrameSparseSchur)->Arg(8)->Iterations(300)->Unit(benchmark::kMillisecond);

}  // namespace

#include "bench/bench_main.inc"
