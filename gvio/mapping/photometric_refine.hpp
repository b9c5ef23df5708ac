#pragma once
// Optional short photometric refinement of a Gaussian map (issue 8): the gray intensity and
// the opacity of every Gaussian are fitted to the keyframe images by Adam (Kingma & Ba 2015)
// on the mean squared error of the EWA splat rendering (SplatRenderer::lossAndGradients, exact
// gradients of the compositing). One keyframe image per step, in turn, as 3D Gaussian
// Splatting does; intensities are kept in [0,1], opacities are stepped as logits. Means and
// covariances are held fixed.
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
  std::vector<double> loss;  // MSE of each step's view before its update
  double mean_iter_ms = 0.0;
};

// cfg.photometric_iters steps (none if 0 or no views); writes intensities back as equal SH DC
// coefficients on the three channels and the opacities.
RefineStats refinePhotometric(std::vector<Gaussian>* gaussians,
                              const std::vector<RefineView>& views, const MappingConfig& cfg);

}  // namespace gvio
