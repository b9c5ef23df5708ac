// Simulator speed: rendering one 752x480 image (2x2 supersampling) single-threaded and split
// over 2 threads, and writing a whole short sequence to disk (render + PNG, 2 threads).
// Issue bar: 60 s (2400 images) in < 2 min on 2 cores, i.e. ~50 ms per image incl. PNG.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "gvio/sim/renderer.hpp"
#include "gvio/sim/simulator.hpp"

namespace {

using namespace gvio;
using namespace gvio::sim;

struct Fixture {
  RigCalibration rig = eurocRig();
  SplineTrajectory traj;
  World world;
  std::unique_ptr<Renderer> renderer;
  explicit Fixture(SceneKind kind) {
    traj = makeTrajectory(MotionPreset::kMedium, 1, 12.0, sceneFlightBox(kind, 1));
    std::vector<Vec3> path;
    for (double t = 0; t < 13.0; t += 0.1) path.push_back(traj.pose(t).translation());
    world = makeWorld(kind, 1, path);
    renderer = std::make_unique<Renderer>(world, rig.stereo, 2);
  }
};

Fixture& fixture(SceneKind kind) {
  static Fixture room(SceneKind::kRoom);
  static Fixture street(SceneKind::kStreet);
  return kind == SceneKind::kRoom ? room : street;
}

void renderImage(benchmark::State& state, SceneKind kind, int threads) {
  Fixture& f = fixture(kind);
  cv::Mat rad;
  double t = 2.0;
  for (auto _ : state) {
    f.renderer->renderParallel(0, f.traj.pose(t) * f.rig.stereo.T_b_c(0), {}, &rad, nullptr,
                               threads);
    benchmark::DoNotOptimize(rad.data);
    t += 0.05;
    if (t > 12.0) t = 2.0;
  }
}

void BM_RenderRoom1Thread(benchmark::State& s) { renderImage(s, SceneKind::kRoom, 1); }
void BM_RenderRoom2Threads(benchmark::State& s) { renderImage(s, SceneKind::kRoom, 2); }
void BM_RenderStreet2Threads(benchmark::State& s) { renderImage(s, SceneKind::kStreet, 2); }
BENCHMARK(BM_RenderRoom1Thread)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderRoom2Threads)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderStreet2Threads)->Unit(benchmark::kMillisecond);

// Whole pipeline: world, rays, IMU, 2 s of stereo frames (80 images) rendered and written as
// PNG on 2 threads. Reported per image.
void BM_WriteSequence(benchmark::State& state) {
  const std::string out = std::filesystem::temp_directory_path() / "gvio_bench_sim";
  for (auto _ : state) {
    SimOptions o;
    o.out_dir = out;
    o.duration_s = 2.0;
    o.standstill_s = 0.5;
    o.threads = 2;
    const SimSummary s = simulate(o);
    state.counters["ms_per_image"] = benchmark::Counter(1e3 * s.render_seconds / (2.0 * s.frames),
                                                        benchmark::Counter::kAvgIterations);
    state.counters["setup_s"] =
        benchmark::Counter(s.setup_seconds, benchmark::Counter::kAvgIterations);
  }
  std::filesystem::remove_all(out);
}
BENCHMARK(BM_WriteSequence)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

#include "bench/bench_main.inc"
