#pragma once
// Dense Schur-complement marginalization into a linear prior (paper eq. 11, first term).
// Given the Gauss-Newton system H dx = -b of the factors touching the variables to remove
// (the first m tangent dimensions), the prior on the remaining ones is
//   H* = H_bb - H_bm H_mm^+ H_mb,   b* = b_b - H_bm H_mm^+ b_m,
// written in square-root form: H* = U S U^T, J_m = S^1/2 U^T, r_m = S^-1/2 U^T b*, so that
// 1/2 |r_m + J_m dx|^2 = 1/2 dx^T H* dx + b*^T dx + const.
#include <Eigen/Core>

namespace gvio {

struct DensePrior {
  Eigen::VectorXd r;  // r_m (rank rows)
  Eigen::MatrixXd J;  // J_m (rank x dim)
  int dim = 0;        // tangent dimension of the kept variables
  int rank = 0;       // eigen directions kept
  double condition = 0.0;  // largest / smallest kept eigenvalue
  double min_eigen = 0.0, max_eigen = 0.0;
};

// Symmetric pseudo-inverse, eigenvalues below rel_threshold * max dropped.
Eigen::MatrixXd pseudoInverseSym(const Eigen::MatrixXd& A, double rel_threshold);

// Eliminates the first m dimensions of (H, b). H* is Jacobi-scaled (unit diagonal) and its
// eigen directions below rel_threshold * max eigenvalue are dropped (no information);
// condition/min/max_eigen refer to the scaled matrix.
DensePrior marginalizeDense(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int m,
                            double rel_threshold);

}  // namespace gvio
