#pragma once
// One interface for left->right stereo correspondence (paper eq. 3): given a stereo pair and
// left feature positions, return right positions, a normalized uncertainty in [0,1] per point
// (when the matcher has one) and validity. Implementations: S-KLT (pyramidal LK), DIS dense
// flow (the default without learned weights) and SEA-RAFT (gvio/learned, through a factory
// that the pipeline hands in: the frontend never depends on LibTorch).
#include <opencv2/core.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"
#include "gvio/frontend/dis_flow.hpp"
#include "gvio/frontend/frontend_config.hpp"
#include "gvio/frontend/klt_tracker.hpp"
#include "gvio/core/measurements.hpp"

namespace gvio {

struct StereoImages {
  cv::Mat left;   // CV_8UC1
  cv::Mat right;  // CV_8UC1
  // Optional pyramids of the same images (buildPyramid), reused by KLT matchers when they
  // have enough levels.
  const Pyramid* left_pyr = nullptr;
  const Pyramid* right_pyr = nullptr;
};

struct StereoMatches {
  std::vector<Vec2> uv_right;
  std::vector<double> uncertainty;  // normalized sigma_hat in [0,1]; empty if the matcher has none
  std::vector<uint8_t> valid;
};

class StereoMatcher {
 public:
  virtual ~StereoMatcher() = default;
  virtual std::string name() const = 0;        // "klt", "dense", "searaft"
  virtual StereoSource source() const = 0;     // stored with each observation
  virtual bool hasUncertainty() const = 0;
  virtual StereoMatches match(const StereoImages& images, const std::vector<Vec2>& uv_left) = 0;
};

// S-KLT: pyramidal LK left->right with the forward-backward check. The initial guess is the
// left ray at `init_depth_m` projected into the right camera (0: the same pixel).
class KltStereoMatcher final : public StereoMatcher {
 public:
  // pyr_levels: pyramid levels used for stereo (the given pyramids must have as many).
  KltStereoMatcher(const KltConfig& cfg, const StereoCalibration& calib, double init_depth_m,
                   int pyr_levels = 3);
  int pyramidLevels() const { return levels_; }
  std::string name() const override { return "klt"; }
  StereoSource source() const override { return StereoSource::kKlt; }
  bool hasUncertainty() const override { return false; }
  StereoMatches match(const StereoImages& images, const std::vector<Vec2>& uv_left) override;

 private:
  KltConfig cfg_;
  StereoCalibration calib_;
  double init_depth_m_;
  int levels_;
};

// Dense flow left->right sampled at the features (eq. 4), with the flow's normalized
// uncertainty sampled the same way. DIS (the classical default: uncertainty = left-right
// consistency error, min-max normalized, eq. 6) or any DenseFlow, e.g. SEA-RAFT from
// gvio/learned (name "searaft", source kLearned).
class DenseStereoMatcher final : public StereoMatcher {
 public:
  explicit DenseStereoMatcher(const DenseConfig& cfg)
      : flow_(std::make_unique<DisFlow>(cfg)), name_("dense"), source_(StereoSource::kDense) {}
  DenseStereoMatcher(std::unique_ptr<DenseFlow> flow, std::string name, StereoSource source)
      : flow_(std::move(flow)), name_(std::move(name)), source_(source) {}
  std::string name() const override { return name_; }
  StereoSource source() const override { return source_; }
  bool hasUncertainty() const override { return true; }
  StereoMatches match(const StereoImages& images, const std::vector<Vec2>& uv_left) override;
  // The last dense outputs (for drawing and tests).
  const cv::Mat& lastFlow() const { return last_flow_; }
  const cv::Mat& lastSigmaHat() const { return last_sigma_hat_; }

 private:
  std::unique_ptr<DenseFlow> flow_;
  std::string name_;
  StereoSource source_;
  cv::Mat last_flow_, last_sigma_hat_;
};

// Builds the learned matcher; installed by the pipeline when gvio/learned and weights exist.
using LearnedMatcherFactory =
    std::function<std::unique_ptr<StereoMatcher>(const FrontendConfig&, const StereoCalibration&)>;
// Builds the learned dense flow for temporal tracking (frontend.temporal.tracker: searaft).
using LearnedFlowFactory = std::function<std::unique_ptr<DenseFlow>(const FrontendConfig&)>;

// "klt" | "dense" | "searaft". "searaft" without a factory throws std::runtime_error
// "SEA-RAFT matcher not built/weights not found ..."; unknown names throw invalid_argument.
std::unique_ptr<StereoMatcher> makeStereoMatcher(const std::string& name,
                                                 const FrontendConfig& cfg,
                                                 const StereoCalibration& calib,
                                                 const LearnedMatcherFactory& learned = {});

}  // namespace gvio
