// gvio flow-eval --dataset DIR[,DIR..] --matcher klt|dense|searaft [--weights F] [--model XS]
//                [--iters N] [--scale S] [--every K] [--config Y] [--set k=v].. [--json FILE]
//   Scores a front-end stereo matcher left -> right on simulated sequences with depth truth
//   (`gvio sim --truth`; truth and masks as `gvio train`, docs/learned.md): dense EPE (dense
//   matchers), EPE at the front-end's features (its grid detector), > 1 px and > 3 px
//   outlier rates, and how sigma_hat ranks the errors (Spearman, AUSE against the oracle).
#include <ATen/Parallel.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "apps/commands.hpp"
#include "gvio/core/config.hpp"
#include "gvio/frontend/frontend_config.hpp"
#include "gvio/frontend/grid_detector.hpp"
#include "gvio/frontend/stereo_matcher.hpp"
#include "gvio/learned/flow_metrics.hpp"
#include "gvio/learned/searaft_matcher.hpp"
#include "gvio/learned/torch_runtime.hpp"
#include "gvio/learned/stereo_data.hpp"
#ifdef GVIO_HAVE_PIPELINE
#include "gvio/pipeline/system_config.hpp"
#endif
#include "gvio/sim/truth.hpp"

namespace gvio::cli {
namespace {

struct FlowEvalRequest {
  std::string dataset, matcher = "searaft", weights, model, config, json;
  std::vector<std::string> sets;
  int iters = -1, scale = 99, every = 10, threads = 0, dense_stride = 2;
};

struct Pools {
  std::vector<float> dense_err, dense_unc, feat_err, feat_unc;
  size_t features = 0, matched = 0, truth_features = 0, pairs = 0;
  double ms = 0;
};

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// Dense errors (every `stride`-th valid pixel) of the matcher's last dense flow.
void poolDense(const DenseStereoMatcher& m, const searaft::StereoTruth& t, int stride, Pools* p) {
  const cv::Mat& f = m.lastFlow();
  const cv::Mat& u = m.lastSigmaHat();
  for (int y = 0; y < f.rows; y += stride)
    for (int x = 0; x < f.cols; x += stride) {
      if (!t.valid.at<uint8_t>(y, x)) continue;
      const cv::Vec2f d = f.at<cv::Vec2f>(y, x) - t.flow.at<cv::Vec2f>(y, x);
      p->dense_err.push_back(std::hypot(d[0], d[1]));
      p->dense_unc.push_back(u.at<float>(y, x));
    }
}

void poolFeatures(const std::vector<Vec2>& uv, const StereoMatches& m, const cv::Mat& depth,
                  const searaft::StereoTruth& t, const StereoCalibration& rig, Pools* p) {
  p->features += uv.size();
  for (size_t i = 0; i < uv.size(); ++i) {
    Vec2 truth;
    const int x = static_cast<int>(std::lround(uv[i].x())),
              y = static_cast<int>(std::lround(uv[i].y()));
    if (!t.valid.at<uint8_t>(y, x) || !sim::trueStereoMatch(depth, uv[i], rig, &truth)) continue;
    ++p->truth_features;
    if (!m.valid[i]) continue;
    ++p->matched;
    p->feat_err.push_back(static_cast<float>((m.uv_right[i] - truth).norm()));
    if (!m.uncertainty.empty()) p->feat_unc.push_back(static_cast<float>(m.uncertainty[i]));
  }
}

nlohmann::json statsJson(const FlowErrorStats& s) {
  nlohmann::json j = {
      {"n", s.n}, {"epe_px", s.epe}, {"median_px", s.median}, {"out1", s.out1}, {"out3", s.out3}};
  if (s.has_uncertainty) {
    j["spearman"] = s.spearman;
    j["ause_px"] = s.ause;
    j["sparsification"] = s.curve;
    j["oracle"] = s.oracle;
  }
  return j;
}

void printRow(const char* what, const FlowErrorStats& s) {
  if (s.has_uncertainty)
    std::printf(
        "  %-9s n %9zu  EPE %7.3f px  median %6.3f  >1px %5.1f%%  >3px %5.1f%%  "
        "Spearman %6.3f  AUSE %6.3f px\n",
        what, s.n, s.epe, s.median, 100 * s.out1, 100 * s.out3, s.spearman, s.ause);
  else
    std::printf(
        "  %-9s n %9zu  EPE %7.3f px  median %6.3f  >1px %5.1f%%  >3px %5.1f%%  "
        "(no uncertainty)\n",
        what, s.n, s.epe, s.median, 100 * s.out1, 100 * s.out3);
}

int runFlowEval(const FlowEvalRequest& q) {
#ifdef GVIO_HAVE_PIPELINE
  // The whole system schema, so that any preset (configs/*.yaml) loads.
  SystemConfig sys;
  loadSystemConfig(&sys, q.config, q.sets);
  const FrontendConfig fc = sys.frontend;
  SearaftConfig sc = sys.searaft;
#else
  FrontendConfig fc;
  SearaftConfig sc;
  ConfigSchema schema;
  bindFrontendConfig(schema, &fc);
  bindSearaftConfig(schema, &sc);
  if (!q.config.empty()) schema.loadYamlFile(q.config);
  for (const std::string& s : q.sets) schema.applyOverride(s);
#endif
  if (!q.weights.empty()) sc.weights = q.weights;
  if (!q.model.empty()) sc.model = q.model;
  if (q.iters >= 0) sc.iters = q.iters;
  if (q.scale != 99) sc.scale = q.scale;
  if (q.threads > 0) sc.threads = q.threads;
  if (q.matcher == "searaft") searaft::configureTorchRuntime(sc.threads);
  const searaft::StereoDataset data(splitList(q.dataset));
  GridDetector detector(fc.detector);
  Pools p;
  bool dense_matcher = false;
  for (size_t s = 0; s < data.numSequences(); ++s) {
    std::unique_ptr<StereoMatcher> m;
    if (q.matcher == "searaft")
      m = std::make_unique<DenseStereoMatcher>(
          std::make_unique<SearaftDenseFlow>(makeSearaftEngine(sc), fc.dense.norm_eps), "searaft",
          StereoSource::kLearned);
    else
      m = makeStereoMatcher(q.matcher, fc, data.rig(s));
    const auto* dense = dynamic_cast<const DenseStereoMatcher*>(m.get());
    dense_matcher = dense != nullptr;
    for (size_t f = 0; f < data.numFrames(s); f += static_cast<size_t>(q.every)) {
      cv::Mat l, r, depth;
      searaft::StereoTruth t;
      data.load(s, f, &l, &r, &t, &depth);
      std::vector<Vec2> uv;
      for (const cv::Point2f& c : detector.detect(l, {})) uv.emplace_back(c.x, c.y);
      const auto t0 = std::chrono::steady_clock::now();
      const StereoMatches mt = m->match(StereoImages{l, r}, uv);
      p.ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      ++p.pairs;
      if (dense) poolDense(*dense, t, q.dense_stride, &p);
      poolFeatures(uv, mt, depth, t, data.rig(s), &p);
    }
  }
  const FlowErrorStats ds = errorStats(p.dense_err, p.dense_unc);
  const FlowErrorStats fs = errorStats(p.feat_err, p.feat_unc);
  std::printf("gvio flow-eval: matcher %s on %zu pair(s) of %zu sequence(s), %.1f ms a pair\n",
              q.matcher.c_str(), p.pairs, data.numSequences(), p.ms / std::max<size_t>(1, p.pairs));
  if (dense_matcher) printRow("dense", ds);
  printRow("features", fs);
  std::printf("  features: %zu detected, %zu with truth, %zu of those matched (%.1f%%)\n",
              p.features, p.truth_features, p.matched,
              100.0 * p.matched / std::max<size_t>(1, p.truth_features));
  nlohmann::json j = {{"matcher", q.matcher},
                      {"dataset", splitList(q.dataset)},
                      {"pairs", p.pairs},
                      {"every", q.every},
                      {"ms_per_pair", p.ms / std::max<size_t>(1, p.pairs)},
                      {"features",
                       {{"detected", p.features},
                        {"with_truth", p.truth_features},
                        {"matched", p.matched},
                        {"stats", statsJson(fs)}}}};
  if (dense_matcher) j["dense"] = statsJson(ds);
  if (q.matcher == "searaft")
    j["searaft"] = {
        {"weights", sc.weights}, {"model", sc.model}, {"iters", sc.iters}, {"scale", sc.scale}};
  if (!q.json.empty()) std::ofstream(q.json) << j.dump(2) << "\n";
  return 0;
}

}  // namespace

void addFlowEval(CLI::App& app, ExitCode* rc) {
  auto q = std::make_shared<FlowEvalRequest>();
  CLI::App* c =
      app.add_subcommand("flow-eval", "score a stereo matcher against simulated depth truth");
  c->add_option("--dataset", q->dataset, "simulated sequences with --truth, comma-separated")
      ->required();
  c->add_option("--matcher", q->matcher, "klt | dense | searaft")
      ->check(CLI::IsMember({"klt", "dense", "searaft"}));
  c->add_option("--weights", q->weights, "SEA-RAFT weights (default: searaft.weights)");
  c->add_option("--model", q->model, "SEA-RAFT architecture (default: searaft.model)");
  c->add_option("--iters", q->iters, "SEA-RAFT refinement iterations (default: searaft.iters)");
  c->add_option("--scale", q->scale, "SEA-RAFT input scale 2^S (default: searaft.scale)");
  c->add_option("--threads", q->threads, "LibTorch threads (default: searaft.threads)");
  c->add_option("--every", q->every, "evaluate every K-th frame")->check(CLI::Range(1, 100000));
  c->add_option("--dense-stride", q->dense_stride, "pool every S-th pixel of the dense flow")
      ->check(CLI::Range(1, 64));
  c->add_option("--config", q->config, "YAML with frontend.* and searaft.* keys");
  c->add_option("--set", q->sets, "key=value override (repeatable)");
  c->add_option("--json", q->json, "write the figures as JSON here");
  c->callback([q, rc] { rc->value = runFlowEval(*q); });
}

}  // namespace gvio::cli
