#pragma once
// Parameter blocks of the window and their manifold.
//   Pose (7): [t_w_b (3), q_w_b (4, Eigen order x y z w)], T_w_b maps body to world.
//   Speed-bias (9): [v_w (3), b_g (3), b_a (3)], Euclidean.
//   Inverse depth (1): rho = 1 / depth along the landmark's bearing in its host left camera.
// Pose perturbation (tangent, 6): d = (dt, dphi) with t (+) d = t + dt (world frame) and
// R (+) d = R Exp(dphi) (right perturbation, body frame), matching Forster et al.
//
// Cost functions compute their Jacobians in the 6-dim tangent space (J6) and hand Ceres the
// ambient 7-column Jacobian J7 = J6 * L, where L (6x7) is a left inverse of the manifold's
// PlusJacobian P (7x6): L P = I, so Ceres' J7 * P is exactly J6.
#include <ceres/manifold.h>

#include "gvio/core/lie.hpp"

namespace gvio {

constexpr int kPoseSize = 7;
constexpr int kPoseDof = 6;
constexpr int kSpeedBiasSize = 9;

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat67 = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;

// Pose block <-> SE3.
SE3 poseFromParams(const double* x);
void poseToParams(const SE3& T, double* x);

// x (+) d and y (-) x for poses, as the manifold defines them.
void posePlus(const double* x, const double* d, double* x_plus_d);
Vec6 poseMinus(const double* y, const double* x);

// The 6x7 left inverse L of PlusJacobian at x.
Mat67 poseLiftMatrix(const double* x);

class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseSize; }
  int TangentSize() const override { return kPoseDof; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

}  // namespace gvio
