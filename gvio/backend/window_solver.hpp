#pragma once
// WindowSolver: Levenberg-Marquardt for the sliding window's structure, replacing Ceres'
// generic DENSE_SCHUR (whose Schur eliminator has no specialization for our 1-dim inverse
// depths, and which rebuilds every matrix per solve).
//
// Problem: "state" blocks (poses on a manifold, speed-biases) and scalar "landmark" blocks
// (inverse depths), residual blocks given as ceres::CostFunction (the existing analytic
// factors) with an optional robust loss. A residual touches any number of state blocks and at
// most one landmark. Each iteration:
//   1. evaluates residuals and Jacobians, lifts pose Jacobians to the tangent space with the
//      manifold's PlusJacobian, applies the loss as Ceres does for rho'' <= 0 (IRLS: scale by
//      sqrt(rho'), the case of Cauchy);
//   2. accumulates the dense normal equations of the states, H = J^T J and g = J^T r, and per
//      landmark its scalar h_ll, g_l and coupling column w_l (nonzero only at the blocks it
//      shares residuals with);
//   3. adds Ceres' LM damping diag(J^T J) / radius (clamped to [1e-6, 1e32]) to every
//      parameter, eliminates each landmark (H -= w_l w_l^T / h_ll, g -= w_l g_l / h_ll),
//      solves H dx = -g by Cholesky and back-substitutes dl = -(g_l + w_l^T dx) / h_ll;
//   4. accepts the step when the cost drops by at least 1e-3 of the model's prediction, and
//      updates the radius as Ceres' LEVENBERG_MARQUARDT strategy does (success: radius /=
//      max(1/3, 1 - (2 rho - 1)^3); failure: radius /= v, v *= 2).
// It stops at max_iterations, when a step lowers the cost by less than function_tolerance of
// it, when the step is negligible (parameter_tolerance) or after max_time_s.
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <vector>

namespace gvio {

// The IRLS weight of a robust loss (Ceres' first-order Corrector, valid for rho'' <= 0, e.g.
// Cauchy): residual and Jacobian are scaled by sqrt(rho'(|r|^2)). *rho0 gets rho(|r|^2).
// Used by WindowSolver and by the marginalization; throws for a loss with rho'' > 0.
double robustWeight(const ceres::LossFunction& loss, double sq_norm, double* rho0 = nullptr);

struct WindowSolverOptions {
  int max_iterations = 8;
  double function_tolerance = 1e-4;
  double parameter_tolerance = 1e-8;
  double initial_trust_region_radius = 1e4;
  double min_relative_decrease = 1e-3;
  double max_time_s = 1e9;
};

struct WindowSolverSummary {
  int iterations = 0;  // evaluations of the linearization, the initial one included
  int successful_steps = 0;
  double initial_cost = 0.0;  // 1/2 sum rho(|r|^2), as Ceres' cost
  double final_cost = 0.0;
  double linear_solver_ms = 0.0;  // elimination + Cholesky + back-substitution
  bool converged = false;
};

// The n x n scratch matrices of a solve. The estimator keeps one across its per-frame solves
// (allocating them afresh costs page faults on every solve); solve() without one uses its own.
struct WindowSolverWorkspace {
  Eigen::MatrixXd H, Hd;
};

class WindowSolver {
 public:
  // State block of `ambient` doubles at x (nullptr manifold: Euclidean; tangent <= 16).
  // Returns its index.
  int addState(double* x, int ambient, const ceres::Manifold* manifold = nullptr);
  // Scalar landmark parameter at x. Returns its index.
  int addLandmark(double* x);
  // A residual block; `params` lists, in the cost function's parameter order, state indices
  // (>= 0) or landmark indices encoded as -1 - index. Not owned: cost and loss must outlive
  // solve(). At most one landmark per residual.
  void addResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                   const std::vector<int>& params);

  WindowSolverSummary solve(const WindowSolverOptions& options,
                            WindowSolverWorkspace* workspace = nullptr);

  // 1/2 sum rho(|r|^2) at the current parameters.
  double cost() const;

  // The covariance of the tangent of state blocks [first_state, first_state + num_states)
  // (in the order they were added) at the current parameters: the inverse of the
  // Gauss-Newton information (robustified Jacobians, landmarks eliminated, no damping),
  // those blocks' rows and columns. One linearization and one Cholesky, as one iteration of
  // solve(). False when the information is not positive definite.
  bool marginalCovariance(int first_state, int num_states, Eigen::MatrixXd* cov,
                          WindowSolverWorkspace* workspace = nullptr);

 private:
  struct State {
    double* x;
    int ambient, tangent, offset;
    const ceres::Manifold* manifold;
  };
  struct Residual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    std::vector<int> params;
    int landmark = -1;   // index, or -1
    int jac_offset = 0;  // into jac_ (rows x total tangent columns of its blocks)
    int res_offset = 0;  // into res_
  };
  // Residuals (robustified) and tangent Jacobians at the current parameters; the cost.
  double linearize();
  void snapshot(std::vector<double>* state_x, std::vector<double>* lm_x) const;
  void restore(const std::vector<double>& state_x, const std::vector<double>& lm_x);

  // Per landmark: a state block it shares residuals with and w_l = sum J_state^T J_l there.
  struct Coupling {
    int state;
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 16, 1> w;  // no heap: blocks <= 16 dims
  };
  void buildNormalEquations(Eigen::MatrixXd* H, Eigen::VectorXd* g);
  bool dampedStep(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, double radius,
                  Eigen::MatrixXd* Hd, Eigen::VectorXd* dx, std::vector<double>* dl) const;
  void reduce(const Eigen::MatrixXd& H, double radius, Eigen::MatrixXd* Hd, Eigen::VectorXd* gs,
              std::vector<double>* hd) const;
  double modelDecrease(const Eigen::VectorXd& dx, const std::vector<double>& dl) const;
  void applyStep(const Eigen::VectorXd& dx, const std::vector<double>& dl);

  std::vector<State> states_;
  std::vector<double*> landmarks_;
  std::vector<Residual> residuals_;
  int dim_ = 0;  // total state tangent size
  std::vector<double> jac_, res_;
  std::vector<std::vector<Coupling>> couple_;  // per landmark, in first-seen order
  std::vector<double> hll_, gl_;               // per landmark: J_l^T J_l, J_l^T r
};

}  // namespace gvio
