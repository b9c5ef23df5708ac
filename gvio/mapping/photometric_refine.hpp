#pragma once
// Optional short photometric refinement of a Gaussian map (issue 8): Adam (Kingma & Ba 2015) on
// the mean squared error of the EWA splat rendering (SplatRenderer::lossAndGradients, exact
// gradients of the compositing), one keyframe image per step in turn, as 3D Gaussian Splatting
// does. What is fitted (MappingConfig::photometric_params):
//   appearance: gray intensities (kept in [0,1]) and opacities (stepped as logits);
//   means:      also the means, as whitened offsets z = L^-1 (mean - mean_0) from the
//               triangulated mean under its propagated covariance Sigma_0 = L L^T, with the
//               Mahalanobis prior lambda / N_px |z|^2 added to each step's loss and the hard
//               bound |z|^2 <= gate (the uncertainty-aware prior: a mean may move along its
//               uncertain directions -- the ray, mostly -- and hardly across them);
//   all:        also the log scales and the rotations (right increments R <- R exp(theta)).
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "gvio/core/camera.hpp"
#include "gvio/mapping/gaussian.hpp"
#include "gvio/mapping/mapping_config.hpp"

namespace gvio {

struct RefineView {
  cv::Mat image;  // CV_8UC1 or CV_32FC1 in [0,1], the camera's size
  const CameraModel* camera = nullptr;
  SE3 T_w_c;  // camera in world
};

struct RefineStats {
  int iterations = 0;
  std::vector<double> loss;  // MSE of each step's view before its update (prior not included)
  double mean_iter_ms = 0.0;
  // Means (photometric_params means/all): how far they moved from their start.
  double mean_shift_m = 0.0;    // mean Euclidean displacement
  double mean_d2 = 0.0;         // mean Mahalanobis |z|^2 under the prior covariance
  double at_gate = 0.0;         // fraction held at the gate
};

// cfg.photometric_iters steps (none if 0 or no views); writes intensities back as equal SH DC
// coefficients on the three channels, the opacities and (means/all) the geometry.
// prior_cov: the covariance of each mean for the prior (same order as *gaussians); null: each
// Gaussian's own covariance. Throws std::invalid_argument on a bad configuration.
RefineStats refinePhotometric(std::vector<Gaussian>* gaussians,
                              const std::vector<RefineView>& views, const MappingConfig& cfg,
                              const std::vector<Mat3>* prior_cov = nullptr);

// Another camera's image resized by `scale` (cv::resize's pixel-centre convention,
// u' = s (u + 0.5) - 0.5): renders the keyframe images kept at reduced resolution.
class ScaledCamera final : public CameraModel {
 public:
  ScaledCamera(const CameraModel& base, double scale);
  bool project(const Vec3& p_c, Vec2* uv, Mat23* J = nullptr) const override;
  bool unproject(const Vec2& uv, Vec3* bearing) const override;
  std::string type() const override { return "scaled-" + base_->type(); }
  std::vector<double> params() const override;  // scale, then the base's
  std::unique_ptr<CameraModel> clone() const override;
  double scale() const { return scale_; }

 private:
  std::shared_ptr<const CameraModel> base_;
  double scale_;
};

}  // namespace gvio
