// Per-stage time of the visual front-end at 752x480 on the real EuRoC fixture images
// (V1_01_inflight10, 10 consecutive in-flight stereo pairs). Each iteration processes one
// frame; the frames cycle so that tracking always has motion. Run with one OpenCV thread
// (the target is per core): bench_frontend --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "gvio/frontend/frontend.hpp"
#include "gvio/frontend/grid_detector.hpp"
#include "gvio/frontend/klt_tracker.hpp"
#include "gvio/frontend/lucas_kanade.hpp"

namespace {

using namespace gvio;

std::string fixtureDir() {
  const char* env = std::getenv("GVIO_SHARED_DIR");
  // Default: ../shared beside the checkout (as CMake's GVIO_SHARED_DIR), found from this file.
  const std::string shared =
      env ? env
          : (std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "shared")
                .string();
  return shared + "/fixtures/euroc/V1_01_inflight10/frontend";
}

const std::vector<StereoFrame>& frames() {
  static const std::vector<StereoFrame> f = [] {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(fixtureDir() + "/cam0"))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    std::vector<StereoFrame> out;
    for (const std::string& n : names) {
      StereoFrame s;
      s.t = std::stoll(n.substr(0, n.find('.')));
      s.index = static_cast<int>(out.size());
      s.left = cv::imread(fixtureDir() + "/cam0/" + n, cv::IMREAD_GRAYSCALE);
      s.right = cv::imread(fixtureDir() + "/cam1/" + n, cv::IMREAD_GRAYSCALE);
      out.push_back(s);
    }
    return out;
  }();
  return f;
}

const StereoCalibration& calib() {
  static const StereoCalibration c = eurocRig().stereo;
  return c;
}

// Plays the 10 frames forward then backward (..., 8, 9, 8, 7, ...) so motion never jumps.
const StereoFrame& frameAt(long i) {
  const long n = static_cast<long>(frames().size());
  const long k = i % (2 * n - 2);
  StereoFrame& f = const_cast<StereoFrame&>(frames()[k < n ? k : 2 * n - 2 - k]);
  return f;
}

void runFrontend(benchmark::State& state, const FrontendConfig& cfg) {
  cv::setNumThreads(1);
  if (frames().empty() || frames()[0].left.empty()) {
    state.SkipWithError("fixture images not found");
    return;
  }
  Frontend fe(cfg, calib());
  long i = 0;
  for (int w = 0; w < 5; ++w) fe.process(frameAt(i++));  // warm up: a full feature pool
  const FrontendStats before = fe.totalStats();
  for (auto _ : state) {
    StereoFrame f = frameAt(i++);
    f.index = static_cast<int>(i);
    benchmark::DoNotOptimize(fe.process(f));
  }
  FrontendStats t = fe.totalStats();
  const double n = t.frames - before.frames;
  state.counters["detect_ms"] = (t.detect_ms - before.detect_ms) / n;
  state.counters["temporal_ms"] = (t.temporal_ms - before.temporal_ms) / n;
  state.counters["stereo_ms"] = (t.stereo_ms - before.stereo_ms) / n;
  state.counters["verify_ms"] = (t.verify_ms - before.verify_ms) / n;
  state.counters["total_ms"] = (t.total_ms - before.total_ms) / n;
  state.counters["features"] = (t.features - before.features) / n;
  state.counters["with_right"] = (t.with_right - before.with_right) / n;
  state.counters["new"] = (t.new_features - before.new_features) / n;
}

FrontendConfig kltConfig() {
  FrontendConfig cfg;
  cfg.stereo.matcher = "klt";
  return cfg;
}

// The 5 ms target: detect + temporal KLT on both streams + KLT stereo + verify.
void BM_FrontendKlt(benchmark::State& s) { runFrontend(s, kltConfig()); }
// The same with OpenCV's Lucas-Kanade kernel instead of gvio's.
void BM_FrontendKltOpenCv(benchmark::State& s) {
  FrontendConfig cfg = kltConfig();
  cfg.klt.impl = "opencv";
  runFrontend(s, cfg);
}
// KLT temporal + DIS stereo (the default without learned weights).
void BM_FrontendDense(benchmark::State& s) { runFrontend(s, FrontendConfig{}); }
void BM_FrontendDenseFast(benchmark::State& s) {
  FrontendConfig cfg;
  cfg.dense.preset = "ultrafast";
  runFrontend(s, cfg);
}
// The KLT configuration with a cap of 300 features per frame.
void BM_FrontendKlt300(benchmark::State& s) {
  FrontendConfig cfg = kltConfig();
  cfg.detector.max_features = 300;
  runFrontend(s, cfg);
}
// A budget profile: 200 features, 15 px KLT window, 2 pyramid levels.
void BM_FrontendKltBudget(benchmark::State& s) {
  FrontendConfig cfg = kltConfig();
  cfg.detector.max_features = 200;
  cfg.klt.win_px = 15;
  cfg.klt.pyr_levels = 2;
  runFrontend(s, cfg);
}

// Sweep of the KLT window side and iteration cap (args: win_px, max_iters, eps*1000,
// fb_max_px*100, pyr_levels, retry_win_px).
void BM_FrontendKltWin(benchmark::State& s) {
  FrontendConfig cfg = kltConfig();
  cfg.klt.win_px = static_cast<int>(s.range(0));
  cfg.klt.max_iters = static_cast<int>(s.range(1));
  cfg.klt.eps = s.range(2) / 1000.0;
  cfg.klt.fb_max_px = s.range(3) / 100.0;
  cfg.klt.pyr_levels = static_cast<int>(s.range(4));
  cfg.klt.retry_win_px = static_cast<int>(s.range(5));
  runFrontend(s, cfg);
}

void BM_Pyramid(benchmark::State& state) {
  cv::setNumThreads(1);
  for (auto _ : state) benchmark::DoNotOptimize(buildPyramid(frames()[0].left, KltConfig{}));
}

void BM_DetectEmpty(benchmark::State& state) {
  cv::setNumThreads(1);
  for (auto _ : state) {
    GridDetector det(DetectorConfig{});
    benchmark::DoNotOptimize(det.detect(frames()[0].left, {}));
  }
}

void BM_KltTrack(benchmark::State& state) {
  cv::setNumThreads(1);
  GridDetector det(DetectorConfig{});
  const auto pts = det.detect(frames()[0].left, {});
  const KltConfig cfg;
  const Pyramid a = buildPyramid(frames()[0].left, cfg), b = buildPyramid(frames()[1].left, cfg);
  for (auto _ : state) benchmark::DoNotOptimize(trackKlt(a, b, pts, nullptr, cfg));
  state.counters["points"] = static_cast<double>(pts.size());
}

// One forward Lucas-Kanade pass (4 levels, 10 iterations, 0.03 px) over the detected
// features of a real frame pair, per kernel (args: kernel 0 OpenCV's calcOpticalFlowPyrLK /
// 1 portable / 2 AVX2 / 3 AVX-512, window side).
void BM_LucasKanade(benchmark::State& state) {
  const auto kernel = static_cast<LkKernel>(state.range(0));
  cv::setNumThreads(1);
  if (state.range(0) != 0 && !lkKernelAvailable(kernel)) {
    state.SkipWithError("kernel not available on this CPU");
    return;
  }
  GridDetector det(DetectorConfig{});
  const auto pts = det.detect(frames()[0].left, {});
  KltConfig cfg;
  // OpenCV's kernel reads derivative images (built with the pyramid for impl=opencv); gvio's
  // takes its gradients from the images.
  if (state.range(0) == 0) cfg.impl = "opencv";
  const Pyramid a = buildPyramid(frames()[0].left, cfg), b = buildPyramid(frames()[1].left, cfg);
  LkParams p;
  p.kernel = kernel;
  p.win_px = static_cast<int>(state.range(1));
  std::vector<cv::Point2f> out;
  std::vector<uint8_t> st;
  const cv::Size win(p.win_px, p.win_px);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, cfg.max_iters, cfg.eps);
  std::vector<float> err;
  for (auto _ : state) {
    if (state.range(0) == 0)
      cv::calcOpticalFlowPyrLK(a, b, pts, out, st, err, win, cfg.pyr_levels, term, 0, cfg.min_eig);
    else
      lucasKanadePyr(a, b, pts, &out, &st, p);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["points"] = static_cast<double>(pts.size());
}

BENCHMARK(BM_FrontendKlt)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontendKltOpenCv)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontendKlt300)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontendKltBudget)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontendDense)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontendDenseFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontendKltWin)
    ->Args({21, 30, 10, 50, 3, 0})
    ->Args({15, 10, 30, 50, 3, 0})
    ->Args({11, 10, 30, 50, 3, 0})
    ->Args({9, 10, 30, 50, 3, 0})
    ->Args({11, 10, 30, 50, 3, 21})
    ->Args({11, 10, 30, 50, 3, 15})
    ->Args({9, 10, 30, 50, 3, 21})
    ->Args({9, 10, 30, 50, 3, 15})
    ->Args({9, 5, 30, 50, 3, 21})
    ->Args({9, 10, 100, 50, 3, 21})
    ->Args({9, 10, 30, 50, 2, 21})
    ->Args({7, 10, 30, 50, 3, 21})
    ->Args({8, 10, 30, 50, 3, 16})
    ->Args({8, 10, 30, 50, 3, 24})
    ->Args({8, 10, 30, 50, 3, 21})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Pyramid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectEmpty)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KltTrack)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LucasKanade)
    ->ArgsProduct({{0, 1, 2, 3}, {8, 9, 21}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

#include "bench/bench_main.inc"
