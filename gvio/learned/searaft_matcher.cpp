#include "gvio/learned/searaft_matcher.hpp"

#include <ATen/Context.h>

#include <stdexcept>

namespace gvio {

void SearaftDenseFlow::computeWithUncertainty(const cv::Mat& a, const cv::Mat& b, cv::Mat* flow,
                                              cv::Mat* sigma_hat) {
  last_ = engine_->compute(a, b, eps_);
  if (flow) *flow = last_.flow;
  if (sigma_hat) *sigma_hat = last_.sigma_hat;
}

std::shared_ptr<searaft::FlowEngine> makeSearaftEngine(const SearaftConfig& cfg) {
  if (cfg.device != "cpu")
    throw std::runtime_error("searaft.device=" + cfg.device +
                             ": this build runs SEA-RAFT on the CPU only (use searaft.device=cpu)");
  searaft::FlowOptions o;
  o.iters = cfg.iters;
  o.scale = cfg.scale;
  o.feature_cache = cfg.feature_cache;
  return std::make_shared<searaft::FlowEngine>(cfg.weights, cfg.model, o);
}

SearaftFactories searaftFactories(const SearaftConfig& cfg) {
  auto shared = std::make_shared<std::shared_ptr<searaft::FlowEngine>>();
  auto engine = [cfg, shared]() {
    if (!*shared) *shared = makeSearaftEngine(cfg);
    return *shared;
  };
  SearaftFactories f;
  f.stereo = [engine](const FrontendConfig& fc, const StereoCalibration&) {
    return std::unique_ptr<StereoMatcher>(std::make_unique<DenseStereoMatcher>(
        std::make_unique<SearaftDenseFlow>(engine(), fc.dense.norm_eps), "searaft",
        StereoSource::kLearned));
  };
  f.temporal = [engine](const FrontendConfig& fc) {
    return std::unique_ptr<DenseFlow>(std::make_unique<SearaftDenseFlow>(engine(), fc.dense.norm_eps));
  };
  return f;
}

}  // namespace gvio
