#pragma once
// A 3D Gaussian primitive in the parameterisation of 3D Gaussian Splatting (Kerbl et al.,
// SIGGRAPH 2023): mean, scales s and rotation q with Sigma = R diag(s^2) R^T, colour as the
// degree-0 spherical-harmonic coefficient (c = 0.5 + C0 f_dc), opacity in (0,1).
#include <array>

#include "gvio/core/lie.hpp"

namespace gvio {

// Y_0^0 = 1 / (2 sqrt(pi)): 3DGS's colour of degree 0 is c = 0.5 + kShC0 * f_dc.
constexpr double kShC0 = 0.28209479177387814;

struct Gaussian {
  Vec3 mean = Vec3::Zero();
  Vec3 scale = Vec3::Constant(0.01);  // standard deviations along the rotation's axes (m)
  Quat rotation = Quat::Identity();   // unit, Hamilton
  std::array<float, 3> f_dc = {0.f, 0.f, 0.f};
  double opacity = 0.5;     // in (0,1)
  Mat3 covariance() const;  // R diag(s^2) R^T
};

// Eigen-decomposition of a symmetric positive (semi)definite covariance: scales = sqrt of the
// eigenvalues clamped to [min_scale, max_scale], rotation = the eigenvectors as the columns
// of a right-handed rotation (a column flipped if det = -1). Ascending scales.
void covarianceToScaleRotation(const Mat3& cov, double min_scale, double max_scale, Vec3* scale,
                               Quat* rotation);
Mat3 scaleRotationToCovariance(const Vec3& scale, const Quat& rotation);

// Chain rule through Sigma = R diag(s^2) R^T: from G = dL/dSigma (symmetric, dL = tr(G dSigma))
// to the gradient with respect to the log scales (s_k = exp(l_k)) and to a right rotation
// increment theta (R <- R exp([theta]x)). With M = R^T G R:
//   dL/dl_k = 2 s_k^2 M_kk,   dL/dtheta_x = 2 (s_1^2 - s_2^2) M_12  (cyclic in x, y, z).
void covarianceGradientToScaleRotation(const Vec3& scale, const Quat& rotation,
                                       const Mat3& dL_dSigma, Vec3* d_log_scale, Vec3* d_theta);

// Gray intensity in [0,1] -> SH DC coefficient (the same for the three channels) and back.
float shDcFromIntensity(double c);
double intensityFromShDc(float f_dc);

double logit(double p);
double sigmoid(double x);

}  // namespace gvio
