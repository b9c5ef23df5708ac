#pragma once
// Classical dense optical flow (OpenCV's DIS, Kroeger et al. ECCV 2016) with a left-right
// consistency uncertainty proxy, normalized as paper eq. 6 normalizes SEA-RAFT's sigma.
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include "gvio/frontend/dense_flow.hpp"
#include "gvio/frontend/frontend_config.hpp"

namespace gvio {

class DisFlow final : public DenseFlow {
 public:
  std::string name() const override { return "dis"; }
  explicit DisFlow(const DenseConfig& cfg);

  // Dense flow a->b (CV_32FC2, a's size): b(x + flow(x)) ~ a(x).
  cv::Mat compute(const cv::Mat& a, const cv::Mat& b);
  // Flow a->b and sigma_hat in [0,1] (CV_32FC1): the a->b->a consistency error, clamped at
  // cfg.fb_cap_px and min-max normalized over the image (eq. 6).
  void computeWithUncertainty(const cv::Mat& a, const cv::Mat& b, cv::Mat* flow,
                              cv::Mat* sigma_hat) override;

 private:
  DenseConfig cfg_;
  cv::Ptr<cv::DISOpticalFlow> dis_;
};

}  // namespace gvio
