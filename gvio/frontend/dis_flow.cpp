#include "gvio/frontend/dis_flow.hpp"

#include <stdexcept>

#include "gvio/frontend/dense_sampling.hpp"

namespace gvio {

DisFlow::DisFlow(const DenseConfig& cfg) : cfg_(cfg) {
  int preset = cv::DISOpticalFlow::PRESET_MEDIUM;
  if (cfg.preset == "ultrafast") preset = cv::DISOpticalFlow::PRESET_ULTRAFAST;
  else if (cfg.preset == "fast") preset = cv::DISOpticalFlow::PRESET_FAST;
  else if (cfg.preset != "medium")
    throw std::invalid_argument("dense.preset: unknown DIS preset '" + cfg.preset + "'");
  dis_ = cv::DISOpticalFlow::create(preset);
  if (cfg.finest_scale >= 0) dis_->setFinestScale(cfg.finest_scale);
  if (cfg.grad_desc_iters >= 0) dis_->setGradientDescentIterations(cfg.grad_desc_iters);
  if (cfg.var_refine_iters >= 0) dis_->setVariationalRefinementIterations(cfg.var_refine_iters);
}

cv::Mat DisFlow::compute(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || a.type() != CV_8UC1 || b.size() != a.size() || b.type() != CV_8UC1)
    throw std::invalid_argument("DisFlow: expected two CV_8UC1 images of one size");
  cv::Mat flow;
  dis_->calc(a, b, flow);
  return flow;
}

void DisFlow::computeWithUncertainty(const cv::Mat& a, const cv::Mat& b, cv::Mat* flow,
                                     cv::Mat* sigma_hat) {
  *flow = compute(a, b);
  const cv::Mat back = compute(b, a);
  *sigma_hat = normalizeMinMax(forwardBackwardError(*flow, back, cfg_.fb_cap_px), cfg_.norm_eps);
}

}  // namespace gvio
