#pragma once
// SEA-RAFT plugged into the front-end: a DenseFlow (T-RAFT: temporal tracking by the network's
// flow) and a StereoMatcher (S-RAFT: flow left->right sampled at the new features, eq. 3-4,
// with sigma_hat of eq. 5-6). Stereo and temporal share one engine, so a frame's encoder
// features are computed once for all the pairs it is in.
#include <memory>

#include "gvio/frontend/frontend_config.hpp"
#include "gvio/frontend/stereo_matcher.hpp"
#include "gvio/learned/searaft_flow.hpp"

namespace gvio {

class SearaftDenseFlow final : public DenseFlow {
 public:
  explicit SearaftDenseFlow(std::shared_ptr<searaft::FlowEngine> engine, double norm_eps = 1e-6)
      : engine_(std::move(engine)), eps_(norm_eps) {}
  std::string name() const override { return "searaft"; }
  void computeWithUncertainty(const cv::Mat& a, const cv::Mat& b, cv::Mat* flow,
                              cv::Mat* sigma_hat) override;
  const searaft::FlowResult& last() const { return last_; }

 private:
  std::shared_ptr<searaft::FlowEngine> engine_;
  double eps_;
  searaft::FlowResult last_;
};

// Builds the engine from the config; throws std::runtime_error with the missing-weights
// message, or when the device is not available in this LibTorch build.
std::shared_ptr<searaft::FlowEngine> makeSearaftEngine(const SearaftConfig& cfg);

// Factories for Runner::setLearned(): built lazily on first use, sharing one engine.
struct SearaftFactories {
  LearnedMatcherFactory stereo;
  LearnedFlowFactory temporal;
};
SearaftFactories searaftFactories(const SearaftConfig& cfg);

}  // namespace gvio
