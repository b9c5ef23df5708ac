// gvio flow --weights FILE.safetensors --model S|M|L --image1 A.png --image2 B.png
//           [--iters N] [--scale S] [--threads T] [--repeat R] [--temporal] --out DIR
//   SEA-RAFT on one image pair (gvio/learned): writes flow.npy (H x W x 2 float32, u then v),
//   info.npy (H x W x 4 float32, the raw info channels after upsampling and cropping),
//   variance.npy (H x W float32, the mixture's per-axis variance, px^2), sigma.png (the
//   normalized uncertainty of eq. 6 as a JET heatmap) and timing.json. --repeat R times R runs
//   after a warm-up; --temporal times the steady state of frame-to-frame use, where image1's
//   features are already cached from the previous pair.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/commands.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/io/image_io.hpp"
#include "gvio/learned/npy.hpp"
#include "gvio/learned/searaft_flow.hpp"
#include "gvio/learned/torch_runtime.hpp"

#include <ATen/Parallel.h>

namespace gvio::cli {
namespace {

struct FlowRequest {
  std::string weights, model = "auto", image1, image2, out;
  int iters = 1, scale = 0, threads = 0, repeat = 0;
  bool temporal = false;
};

int runFlow(const FlowRequest& q) {
  namespace fs = std::filesystem;
  auto read = [](const std::string& p) {
    return imageFileSupported(p) ? cv::imread(p, cv::IMREAD_UNCHANGED) : cv::Mat();
  };
  const cv::Mat a = read(q.image1);
  const cv::Mat b = read(q.image2);
  for (const auto& [img, path] : {std::pair{a, q.image1}, std::pair{b, q.image2}})
    if (img.empty()) {
      std::fprintf(stderr, "gvio flow: cannot read image '%s'\n", path.c_str());
      return 1;
    }
  auto to8 = [](const cv::Mat& m) {
    cv::Mat r = m;
    if (m.depth() == CV_16U) m.convertTo(r, CV_8U, 1.0 / 256.0);
    if (r.channels() == 4) cv::cvtColor(r, r, cv::COLOR_BGRA2BGR);
    return r;
  };
  const cv::Mat A = to8(a), B = to8(b);
  searaft::FlowOptions opt;
  opt.iters = q.iters;
  opt.scale = q.scale;
  searaft::configureTorchRuntime(q.threads);  // process-wide: the application's to set
  searaft::FlowEngine engine(q.weights, q.model, opt);
  fs::create_directories(q.out);

  auto once = [&](searaft::FlowResult* r) {
    if (q.temporal) {
      engine.clearCache();
      engine.prime(A);
    }
    const auto t0 = std::chrono::steady_clock::now();
    *r = engine.compute(A, B);
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  searaft::FlowResult r;
  std::vector<double> times;
  std::vector<searaft::Timing> parts;
  if (q.repeat > 0) once(&r);  // warm-up (allocations, oneDNN primitive caches)
  for (int i = 0; i < std::max(1, q.repeat); ++i) {
    if (!q.temporal) engine.clearCache();
    times.push_back(once(&r));
    parts.push_back(engine.lastTiming());
  }

  const int H = r.flow.rows, W = r.flow.cols;
  writeNpyF32((fs::path(q.out) / "flow.npy").string(), {H, W, 2}, r.flow.ptr<float>());
  writeNpyF32((fs::path(q.out) / "info.npy").string(), {H, W, 4}, r.info.ptr<float>());
  writeNpyF32((fs::path(q.out) / "variance.npy").string(), {H, W}, r.variance.ptr<float>());
  cv::Mat heat8, heat;
  r.sigma_hat.convertTo(heat8, CV_8U, 255.0);
  cv::applyColorMap(heat8, heat, cv::COLORMAP_JET);
  cv::imwrite((fs::path(q.out) / "sigma.png").string(), heat);

  std::vector<double> sorted = times;
  std::sort(sorted.begin(), sorted.end());
  const searaft::Timing& tp = parts[std::min_element(times.begin(), times.end()) - times.begin()];
  nlohmann::json j = {
      {"model", q.model}, {"iters", q.iters}, {"scale", q.scale}, {"temporal", q.temporal},
      {"width", W}, {"height", H}, {"threads", at::get_num_threads()}, {"runs_ms", times},
      {"min_ms", sorted.front()}, {"median_ms", sorted[sorted.size() / 2]},
      {"fastest_run_parts_ms",
       {{"context", tp.context}, {"features", tp.features}, {"pyramid", tp.pyramid},
        {"lookup", tp.lookup}, {"update", tp.update}, {"heads", tp.heads},
        {"upsample", tp.upsample}}}};
  writeFileAtomic((fs::path(q.out) / "timing.json").string(), j.dump(2) + "\n");
  std::printf("gvio flow: %dx%d, model %s, %d iteration(s), scale %d%s: min %.1f ms, median %.1f ms "
              "over %zu run(s)\n  context %.1f  features %.1f  lookup %.1f  update %.1f  heads %.1f  "
              "upsample %.1f ms\n  wrote %s/{flow.npy,info.npy,variance.npy,sigma.png,timing.json}\n",
              W, H, q.model.c_str(), q.iters, q.scale, q.temporal ? " (temporal: image1 cached)" : "",
              sorted.front(), sorted[sorted.size() / 2], times.size(), tp.context, tp.features,
              tp.lookup, tp.update, tp.heads, tp.upsample, q.out.c_str());
  return 0;
}

}  // namespace

void addFlow(CLI::App& app, ExitCode* rc) {
  auto q = std::make_shared<FlowRequest>();
  CLI::App* c = app.add_subcommand("flow", "SEA-RAFT dense flow and uncertainty for one image pair");
  c->add_option("--weights", q->weights, "SEA-RAFT checkpoint (.safetensors)")->required();
  c->add_option("--model", q->model, "auto (from the file, else S) | S | M | L | XS")
      ->check(CLI::IsMember({"auto", "S", "M", "L", "XS", "s", "m", "l", "xs"}));
  c->add_option("--image1", q->image1, "first image (8/16-bit gray or colour)")->required();
  c->add_option("--image2", q->image2, "second image")->required();
  c->add_option("--iters", q->iters, "refinement iterations (default 1)")->check(CLI::Range(0, 64));
  c->add_option("--scale", q->scale, "run at 2^scale resolution (-1: half)")->check(CLI::Range(-3, 1));
  c->add_option("--threads", q->threads, "LibTorch threads (0: all cores)")->check(CLI::Range(0, 1024));
  c->add_option("--repeat", q->repeat, "timed runs after one warm-up (0: one untimed-warm-up-free run)")
      ->check(CLI::Range(0, 100000));
  c->add_flag("--temporal", q->temporal, "time with image1's features cached (frame-to-frame use)");
  c->add_option("--out", q->out, "output folder")->required();
  c->callback([q, rc] { rc->value = runFlow(*q); });
}

}  // namespace gvio::cli
