// SEA-RAFT speed on one 480x752 EuRoC stereo pair (real cam0/cam1 images of the shared
// V1_01 fixture) with the fixture's S weights (random values: speed does not depend on them).
// Cases: full resolution and half (scale -1), 1 and 4 iterations, stereo (both images new)
// and temporal (image1's features cached from the previous pair); S and gvio's XS. Reference: the official
// implementation takes 2.4 s min / 2.7 s median for S, 1 iteration, 480x752 on this 2-core CPU
// (issue #7, Debian torch 1.13, 2 threads).
//   build/bin/bench_searaft --benchmark_min_time=3   (GVIO_BENCH_THREADS=n: n threads, else all)
#include <benchmark/benchmark.h>

#include <ATen/Parallel.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "gvio/learned/searaft_flow.hpp"
#include "gvio/learned/torch_runtime.hpp"
#include "gvio/learned/searaft_train.hpp"

namespace {

const std::string kShared = GVIO_SHARED_DIR;

std::shared_ptr<gvio::searaft::Network> net() {
  static auto n = [] {
    auto m = std::make_shared<gvio::searaft::Network>(gvio::searaft::modelConfig("S"));
    m->load(gvio::SafetensorsFile::read(kShared + "/searaft/fixture/weights_S_random.safetensors"));
    return m;
  }();
  return n;
}

// XS (gvio's CPU model) with random weights from its training initialisation.
std::shared_ptr<gvio::searaft::Network> netXs() {
  static auto n = [] {
    gvio::searaft::TrainNet t(gvio::searaft::modelConfig("XS"));
    auto m = std::make_shared<gvio::searaft::Network>(gvio::searaft::modelConfig("XS"));
    m->load(gvio::SafetensorsFile::parse(gvio::writeSafetensors(t.stateTensors()), "XS random"));
    return m;
  }();
  return n;
}

cv::Mat image(int cam) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(kShared) / "fixtures/euroc/V1_01_static95/mav0" /
                       ("cam" + std::to_string(cam)) / "data";
  fs::path first;
  for (const auto& e : fs::directory_iterator(dir))
    if (first.empty() || e.path() < first) first = e.path();
  return cv::imread(first.string(), cv::IMREAD_GRAYSCALE);
}

void BM_Searaft(benchmark::State& st) {
  gvio::searaft::FlowOptions o;
  o.iters = static_cast<int>(st.range(0));
  o.scale = static_cast<int>(st.range(1));
  const bool temporal = st.range(2) != 0;
  const bool xs = st.range(3) != 0;
  gvio::searaft::configureTorchRuntime(
      std::getenv("GVIO_BENCH_THREADS") ? std::atoi(std::getenv("GVIO_BENCH_THREADS")) : 0);
  gvio::searaft::FlowEngine e(xs ? netXs() : net(), o);
  const cv::Mat a = image(0), b = image(1);
  double parts[5] = {0, 0, 0, 0, 0};
  for (auto _ : st) {
    st.PauseTiming();
    e.clearCache();
    if (temporal) e.prime(a);
    st.ResumeTiming();
    benchmark::DoNotOptimize(e.compute(a, b));
    const auto& t = e.lastTiming();
    parts[0] += t.context, parts[1] += t.features, parts[2] += t.lookup + t.pyramid,
        parts[3] += t.update + t.heads + t.upsample;
    parts[4] += e.lastPrePostMs();
  }
  const double n = static_cast<double>(st.iterations());
  st.counters["context_ms"] = parts[0] / n;
  st.counters["features_ms"] = parts[1] / n;
  st.counters["corr_ms"] = parts[2] / n;
  st.counters["update_heads_up_ms"] = parts[3] / n;
  st.counters["prepost_ms"] = parts[4] / n;
  st.counters["threads"] = at::get_num_threads();
  st.SetLabel(std::string(xs ? "XS " : "S ") + std::to_string(a.cols) + "x" +
              std::to_string(a.rows) + (temporal ? " temporal" : " stereo"));
}
// args: iters, scale, temporal, XS
BENCHMARK(BM_Searaft)
    ->Args({1, 0, 0, 0})
    ->Args({1, 0, 1, 0})
    ->Args({4, 0, 0, 0})
    ->Args({1, -1, 0, 0})
    ->Args({1, -1, 1, 0})
    ->Args({1, -1, 0, 1})
    ->Args({1, -1, 1, 1})
    ->Args({1, 0, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

#include "bench/bench_main.inc"
