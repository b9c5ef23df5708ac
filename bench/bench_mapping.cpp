// Mapping speed on this CPU (issue 8 bars): building the map per keyframe (dense stereo at the
// default stride 4 + DLT/Gauss-Newton triangulation with eq. 12-13 covariance + voxel fusion)
// and rendering one 752x480 frame of the resulting map by EWA splatting, 1 and 2 threads;
// one step of the photometric refinement (loss + exact colour/opacity gradients of one 752x480
// keyframe + Adam update).
// The data: a short simulated room sequence (written once to the temp folder).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/mapping/gaussian_mapper.hpp"
#include "gvio/mapping/map_evaluation.hpp"
#include "gvio/mapping/photometric_refine.hpp"
#include "gvio/mapping/splat_renderer.hpp"
#include "gvio/mapping/triangulation.hpp"
#include "gvio/sim/simulator.hpp"

namespace {

using namespace gvio;

struct Data {
  std::vector<StereoFrame> frames;
  std::vector<SE3> poses;
  RigCalibration rig;
  Data() {
    const auto dir = std::filesystem::temp_directory_path() / "gvio_bench_mapping_room";
    if (!std::filesystem::exists(dir / "mav0" / "cam0" / "data.csv")) {
      sim::SimOptions o;
      o.out_dir = dir.string();
      o.duration_s = 1.0;
      o.standstill_s = 0.0;
      o.threads = 2;
      sim::simulate(o);
    }
    EurocReader reader(dir.string());
    rig = reader.calibration();
    const std::vector<StampedPose> gt = readTrajectory(*reader.groundTruthPath());
    DatasetEvent ev;
    while (reader.next(&ev)) {
      if (ev.type != DatasetEvent::Type::kFrame || ev.frame.index % 5 != 0) continue;
      SE3 T;
      if (!interpolatePose(gt, ev.frame.t, &T)) continue;
      frames.push_back(ev.frame);
      poses.push_back(T);
    }
  }
};

Data& data() {
  static Data d;
  return d;
}

void BM_MapKeyframe(benchmark::State& state) {
  Data& d = data();
  MappingConfig cfg;
  cfg.stride_px = static_cast<int>(state.range(0));
  GaussianMapper mapper(cfg, FrontendConfig(), d.rig.stereo);
  size_t i = 0;
  for (auto _ : state) {
    mapper.addKeyframe(d.frames[i % d.frames.size()], d.poses[i % d.frames.size()]);
    ++i;
  }
  state.counters["gaussians"] = static_cast<double>(mapper.map().size());
  state.counters["points_per_kf"] =
      static_cast<double>(mapper.stats().triangulation.ok) / std::max(mapper.stats().keyframes, 1);
}
BENCHMARK(BM_MapKeyframe)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

void BM_TriangulateStereoPoint(benchmark::State& state) {
  const RigCalibration rig = eurocRig();
  const Vec3 p(0.4, -0.2, 2.5);
  Vec2 uv_l, uv_r;
  rig.stereo.camera(0).project(p, &uv_l);
  rig.stereo.camera(1).project(rig.stereo.T_c1_c0() * p, &uv_r);
  const Mat2 S = Mat2::Identity();
  StereoPoint sp;
  for (auto _ : state) {
    benchmark::DoNotOptimize(triangulateStereo(rig.stereo, uv_l, uv_r, S, S * 2.0, {}, &sp));
  }
}
BENCHMARK(BM_TriangulateStereoPoint);

void BM_RenderFrame(benchmark::State& state) {
  Data& d = data();
  MappingConfig cfg;
  cfg.render_threads = static_cast<int>(state.range(0));
  GaussianMapper mapper(cfg, FrontendConfig(), d.rig.stereo);
  for (size_t i = 0; i < d.frames.size(); ++i) mapper.addKeyframe(d.frames[i], d.poses[i]);
  const std::vector<Gaussian> gs = mapper.map().gaussians();
  const SplatRenderer renderer(cfg);
  const SE3 T_w_c = d.poses[d.poses.size() / 2] * d.rig.stereo.T_b_c(0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(renderer.render(gs, d.rig.stereo.camera(0), T_w_c));
  }
  state.counters["gaussians"] = static_cast<double>(gs.size());
}
BENCHMARK(BM_RenderFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_RefineStep(benchmark::State& state) {
  Data& d = data();
  MappingConfig cfg;
  cfg.render_threads = static_cast<int>(state.range(0));
  GaussianMapper mapper(cfg, FrontendConfig(), d.rig.stereo);
  for (size_t i = 0; i < d.frames.size(); ++i) mapper.addKeyframe(d.frames[i], d.poses[i]);
  std::vector<Gaussian> gs = mapper.map().gaussians();
  std::vector<RefineView> views;
  for (size_t i = 0; i < d.frames.size(); ++i)
    views.push_back(
        RefineView{d.frames[i].left, &d.rig.stereo.camera(0), d.poses[i] * d.rig.stereo.T_b_c(0)});
  cfg.photometric_iters = 1;
  // Second argument: 0 appearance, 1 means (prior: the propagated covariance), 2 all.
  cfg.photometric_params = std::vector<std::string>{"appearance", "means", "all"}[state.range(1)];
  const std::vector<Mat3> prior = mapper.map().meanCovariances();
  for (auto _ : state) {
    std::rotate(views.begin(), views.begin() + 1, views.end());  // the next keyframe each step
    benchmark::DoNotOptimize(refinePhotometric(&gs, views, cfg, &prior));
  }
  state.counters["gaussians"] = static_cast<double>(gs.size());
  state.SetLabel(cfg.photometric_params);
}
BENCHMARK(BM_RefineStep)
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace

#include "bench/bench_main.inc"
