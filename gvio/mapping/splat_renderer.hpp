#pragma once
// CPU renderer of a Gaussian map by EWA splatting (Zwicker et al. 2002, as 3D Gaussian
// Splatting uses it): each Gaussian is projected through the camera model linearised at its
// mean (Sigma_2d = J R_c_w Sigma R_c_w^T J^T + dilation I, J the 2x3 projection Jacobian,
// distortion included), binned into screen tiles, sorted by depth and alpha-composited front
// to back: C = sum_i c_i a_i prod_{j<i} (1 - a_j), a_i = o_i exp(-d^T Sigma_2d^-1 d / 2).
#include <opencv2/core.hpp>
#include <vector>

#include "gvio/core/camera.hpp"
#include "gvio/mapping/gaussian.hpp"
#include "gvio/mapping/mapping_config.hpp"

namespace gvio {

struct RenderResult {
  cv::Mat image;             // CV_32FC1 intensity in [0,1] (colour's mean over the channels)
  cv::Mat alpha;             // CV_32FC1 accumulated opacity 1 - prod(1 - a_i)
  int splats = 0;            // Gaussians that reached the image
  int64_t tile_entries = 0;  // (Gaussian, tile) pairs composited
};

// Gradients of a photometric loss with respect to what the compositing sees of each input
// Gaussian (same indexing as the input vector; zero for Gaussians that reach no pixel).
struct SplatGradients {
  bool geometry = false;            // in: also d_mean and d_cov (costs a pass over the splats)
  std::vector<double> d_intensity;  // dL/dc_i, c_i the gray intensity composited (clamped)
  std::vector<double> d_opacity;    // dL/do_i
  std::vector<Vec3> d_mean;         // dL/dmean_i (world), geometry only
  std::vector<Mat3> d_cov;          // dL/dSigma_i (world, symmetric: dL = tr(G dSigma)), geometry only
};

class SplatRenderer {
 public:
  explicit SplatRenderer(const MappingConfig& cfg) : cfg_(cfg) {}
  // Renders the camera `cam` at pose T_w_c (camera in world).
  RenderResult render(const std::vector<Gaussian>& gaussians, const CameraModel& cam,
                      const SE3& T_w_c) const;

  // The photometric loss L = mean over pixels of (C - I)^2 of the rendering C against `target`
  // (CV_8UC1 in [0,255] or CV_32FC1 in [0,1], the camera's size) and its exact gradient with
  // respect to each Gaussian's intensity and opacity, by differentiating the front-to-back
  // compositing back to front: with T_i the transmittance before splat i and B_i the colour
  // composited behind it (B = background after the last, B_{i-1} = c_i a_i + (1 - a_i) B_i),
  //   dC/dc_i = a_i T_i,   dC/da_i = T_i (c_i - B_i),   da_i/do_i = G_i (0 where a_i = 0.99).
  // With grads->geometry, also through G_i = exp(-d^T Q d / 2) (d = pixel - centre, Q the conic
  // Sigma_2d^-1) to the centre and the conic, then dL/dSigma_2d = -Q (dL/dQ) Q, and through
  // Sigma_2d = J R_c_w Sigma R_c_w^T J^T + dilation I and uv = pi(R_c_w mean + t) to the world
  // mean (both the centre's and the Jacobian's dependence on it; dJ/dp_c, the camera model's
  // curvature, by central differences of its analytic Jacobian) and the world covariance.
  // Projection and culling are as in render(); the culling and tile bounds are held fixed.
  double lossAndGradients(const std::vector<Gaussian>& gaussians, const CameraModel& cam,
                          const SE3& T_w_c, const cv::Mat& target, SplatGradients* grads,
                          RenderResult* rendered = nullptr) const;

 private:
  MappingConfig cfg_;
};

}  // namespace gvio
