#include "gvio/backend/marginalization.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>

namespace gvio {

Eigen::MatrixXd pseudoInverseSym(const Eigen::MatrixXd& A, double rel_threshold) {
  if (A.rows() == 0) return A;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const Eigen::VectorXd& s = es.eigenvalues();
  const double tol = std::max(s.maxCoeff(), 0.0) * rel_threshold;
  Eigen::VectorXd inv(s.size());
  for (int i = 0; i < s.size(); ++i) inv[i] = s[i] > tol && s[i] > 0 ? 1.0 / s[i] : 0.0;
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

DensePrior marginalizeDense(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int m,
                            double rel_threshold) {
  const int n = static_cast<int>(H.rows());
  const int k = n - m;
  DensePrior out;
  out.dim = k;
  if (k <= 0) return out;
  Eigen::MatrixXd Hs = H.bottomRightCorner(k, k);
  Eigen::VectorXd bs = b.tail(k);
  if (m > 0) {
    const Eigen::MatrixXd Hmm_inv = pseudoInverseSym(H.topLeftCorner(m, m), 1e-12);
    const Eigen::MatrixXd Hbm = H.bottomLeftCorner(k, m);
    const Eigen::MatrixXd HbmHinv = Hbm * Hmm_inv;
    Hs -= HbmHinv * Hbm.transpose();
    bs -= HbmHinv * b.head(m);
  }
  // Jacobi scaling before the eigen decomposition: the blocks mix units (rad, m, m/s, bias)
  // and information spans ~1e10, so a relative threshold on the raw eigenvalues would drop
  // well-determined directions of weakly weighted variables.
  Eigen::VectorXd d(k);
  for (int i = 0; i < k; ++i) d[i] = Hs(i, i) > 0.0 ? 1.0 / std::sqrt(Hs(i, i)) : 1.0;
  const Eigen::MatrixXd Hn = d.asDiagonal() * (0.5 * (Hs + Hs.transpose())) * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hn);
  const Eigen::VectorXd& s = es.eigenvalues();
  const double smax = std::max(s.maxCoeff(), 0.0);
  const double tol = std::max(smax * rel_threshold, 1e-300);
  std::vector<int> keep;
  for (int i = 0; i < s.size(); ++i)
    if (s[i] > tol) keep.push_back(i);
  out.rank = static_cast<int>(keep.size());
  out.J.resize(out.rank, k);
  out.r.resize(out.rank);
  // Hs = D^-1 U S U^T D^-1  =>  J = S^1/2 U^T D^-1,  r = S^-1/2 U^T D b*.
  const Eigen::VectorXd bn = d.asDiagonal() * bs;
  for (int j = 0; j < out.rank; ++j) {
    const double lam = s[keep[j]];
    const Eigen::VectorXd u = es.eigenvectors().col(keep[j]);
    out.J.row(j) = std::sqrt(lam) * u.cwiseQuotient(d).transpose();
    out.r[j] = u.dot(bn) / std::sqrt(lam);
  }
  if (out.rank > 0) {
    out.min_eigen = s[keep.front()];
    out.max_eigen = s[keep.back()];
    out.condition = out.max_eigen / out.min_eigen;
  }
  return out;
}

}  // namespace gvio
