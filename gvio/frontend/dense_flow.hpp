#pragma once
// One interface for dense optical flow with a normalized uncertainty: the classical DIS flow
// (gvio/frontend/dis_flow.hpp) and SEA-RAFT (gvio/learned, which implements it without the
// front-end depending on LibTorch). Used by the dense stereo matchers (eq. 3-4) and by the
// dense temporal trackers (the "T-RAFT" ablation).
#include <opencv2/core.hpp>

#include <string>

namespace gvio {

class DenseFlow {
 public:
  virtual ~DenseFlow() = default;
  virtual std::string name() const = 0;  // "dis", "searaft"
  // Flow a->b (CV_32FC2, a's size: b(x + flow(x)) ~ a(x)) and sigma_hat in [0,1]
  // (CV_32FC1, min-max normalized over the image, eq. 6).
  virtual void computeWithUncertainty(const cv::Mat& a, const cv::Mat& b, cv::Mat* flow,
                                      cv::Mat* sigma_hat) = 0;
};

}  // namespace gvio
