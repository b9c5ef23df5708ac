#include "gvio/mapping/gaussian.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace gvio {

Mat3 Gaussian::covariance() const { return scaleRotationToCovariance(scale, rotation); }

void covarianceToScaleRotation(const Mat3& cov, double min_scale, double max_scale, Vec3* scale,
                               Quat* rotation) {
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (cov + cov.transpose()));
  Mat3 R = eig.eigenvectors();
  if (R.determinant() < 0.0) R.col(2) = -R.col(2);  // right-handed: a rotation, not a reflection
  for (int i = 0; i < 3; ++i)
    (*scale)(i) = std::clamp(std::sqrt(std::max(eig.eigenvalues()(i), 0.0)), min_scale, max_scale);
  *rotation = Quat(R).normalized();
  if (rotation->w() < 0.0) rotation->coeffs() = -rotation->coeffs();  // canonical sign, w >= 0
}

Mat3 scaleRotationToCovariance(const Vec3& scale, const Quat& rotation) {
  const Mat3 R = rotation.normalized().toRotationMatrix();
  return R * scale.cwiseAbs2().asDiagonal() * R.transpose();
}

void covarianceGradientToScaleRotation(const Vec3& scale, const Quat& rotation,
                                       const Mat3& dL_dSigma, Vec3* d_log_scale, Vec3* d_theta) {
  const Mat3 R = rotation.normalized().toRotationMatrix();
  const Mat3 G = 0.5 * (dL_dSigma + dL_dSigma.transpose());
  const Mat3 M = R.transpose() * G * R;
  const Vec3 s2 = scale.cwiseAbs2();
  for (int k = 0; k < 3; ++k) (*d_log_scale)(k) = 2.0 * s2(k) * M(k, k);
  // dSigma = R ([theta]x S^2 - S^2 [theta]x) R^T; tr(M dSigma) picks (s_i^2 - s_j^2) M_ij.
  *d_theta = 2.0 * Vec3((s2(1) - s2(2)) * M(1, 2), (s2(2) - s2(0)) * M(2, 0),
                        (s2(0) - s2(1)) * M(0, 1));
}

float shDcFromIntensity(double c) { return static_cast<float>((c - 0.5) / kShC0); }
double intensityFromShDc(float f_dc) { return 0.5 + kShC0 * f_dc; }

double logit(double p) {
  p = std::clamp(p, 1e-6, 1.0 - 1e-6);
  return std::log(p / (1.0 - p));
}
double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace gvio
