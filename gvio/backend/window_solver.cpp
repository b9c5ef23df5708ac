#include "gvio/backend/window_solver.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gvio {
namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Ceres' LM diagonal: diag(J^T J) clamped to [1e-6, 1e32].
double lmDiagonal(double d) { return std::clamp(d, 1e-6, 1e32); }

}  // namespace

int WindowSolver::addState(double* x, int ambient, const ceres::Manifold* manifold) {
  if (!x || ambient <= 0) throw std::invalid_argument("WindowSolver::addState: bad block");
  if (manifold && manifold->AmbientSize() != ambient)
    throw std::invalid_argument("WindowSolver::addState: manifold size mismatch");
  State s{x, ambient, manifold ? manifold->TangentSize() : ambient, dim_, manifold};
  if (s.tangent > 16) throw std::invalid_argument("WindowSolver::addState: more than 16 dims");
  dim_ += s.tangent;
  states_.push_back(s);
  return static_cast<int>(states_.size()) - 1;
}

int WindowSolver::addLandmark(double* x) {
  if (!x) throw std::invalid_argument("WindowSolver::addLandmark: null");
  landmarks_.push_back(x);
  return static_cast<int>(landmarks_.size()) - 1;
}

void WindowSolver::addResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                               const std::vector<int>& params) {
  if (!cost) throw std::invalid_argument("WindowSolver::addResidual: null cost");
  const auto& sizes = cost->parameter_block_sizes();
  if (sizes.size() != params.size())
    throw std::invalid_argument("WindowSolver::addResidual: parameter count mismatch");
  for (size_t a = 0; a < params.size(); ++a)
    for (size_t b = a + 1; b < params.size(); ++b)
      if (params[a] == params[b])
        throw std::invalid_argument("WindowSolver::addResidual: a block appears twice");
  Residual r{cost, loss, params};
  for (size_t k = 0; k < params.size(); ++k) {
    const int p = params[k];
    if (p >= 0) {
      if (p >= static_cast<int>(states_.size()) || sizes[k] != states_[p].ambient)
        throw std::invalid_argument("WindowSolver::addResidual: bad state block");
    } else {
      const int l = -1 - p;
      if (l >= static_cast<int>(landmarks_.size()) || sizes[k] != 1 || r.landmark >= 0)
        throw std::invalid_argument("WindowSolver::addResidual: bad landmark (at most one)");
      r.landmark = l;
    }
  }
  residuals_.push_back(std::move(r));
}

double robustWeight(const ceres::LossFunction& loss, double sq_norm, double* rho0) {
  double rho[3];
  loss.Evaluate(sq_norm, rho);
  // A loss with rho'' > 0 would need Ceres' second-order correction.
  if (rho[2] > 0.0) throw std::invalid_argument("robustWeight: loss with rho'' > 0");
  if (rho0) *rho0 = rho[0];
  return std::sqrt(std::max(rho[1], 0.0));
}

double WindowSolver::linearize() {
  // Tangent lift of every state block at the current point: P (ambient x tangent).
  std::vector<RowMat> lift(states_.size());
  for (size_t i = 0; i < states_.size(); ++i) {
    const State& s = states_[i];
    if (!s.manifold) continue;
    lift[i].resize(s.ambient, s.tangent);
    if (!s.manifold->PlusJacobian(s.x, lift[i].data()))
      throw std::runtime_error("WindowSolver: PlusJacobian failed");
  }
  size_t jac_size = 0, res_size = 0;
  for (Residual& r : residuals_) {
    const int m = r.cost->num_residuals();
    r.jac_offset = static_cast<int>(jac_size);
    r.res_offset = static_cast<int>(res_size);
    int cols = 0;
    for (int p : r.params) cols += p >= 0 ? states_[p].tangent : 1;
    jac_size += static_cast<size_t>(m) * cols;
    res_size += m;
  }
  jac_.assign(jac_size, 0.0);
  res_.assign(res_size, 0.0);
  double cost = 0.0;
  std::vector<const double*> params;
  std::vector<double*> jac_ptrs;
  std::vector<RowMat> amb;
  for (Residual& r : residuals_) {
    const int m = r.cost->num_residuals();
    const auto& sizes = r.cost->parameter_block_sizes();
    params.resize(r.params.size());
    jac_ptrs.resize(r.params.size());
    amb.resize(r.params.size());
    for (size_t k = 0; k < r.params.size(); ++k) {
      const int p = r.params[k];
      params[k] = p >= 0 ? states_[p].x : landmarks_[-1 - p];
      amb[k].resize(m, sizes[k]);
      jac_ptrs[k] = amb[k].data();
    }
    double* res = &res_[r.res_offset];
    if (!r.cost->Evaluate(params.data(), res, jac_ptrs.data()))
      throw std::runtime_error("WindowSolver: cost function evaluation failed");
    Eigen::Map<Eigen::VectorXd> rv(res, m);
    double scale = 1.0;
    const double sq = rv.squaredNorm();
    if (r.loss) {
      double rho0 = 0.0;
      scale = robustWeight(*r.loss, sq, &rho0);
      cost += 0.5 * rho0;
      rv *= scale;
    } else {
      cost += 0.5 * sq;
    }
    double* out = &jac_[r.jac_offset];
    for (size_t k = 0; k < r.params.size(); ++k) {
      const int p = r.params[k];
      const int t = p >= 0 ? states_[p].tangent : 1;
      Eigen::Map<RowMat> J(out, m, t);
      if (p >= 0 && states_[p].manifold)
        J.noalias() = scale * amb[k].lazyProduct(lift[p]);
      else
        J = scale * amb[k];
      out += static_cast<size_t>(m) * t;
    }
  }
  return cost;
}

double WindowSolver::cost() const {
  double c = 0.0;
  std::vector<const double*> params;
  std::vector<double> res;
  for (const Residual& r : residuals_) {
    params.resize(r.params.size());
    for (size_t k = 0; k < r.params.size(); ++k) {
      const int p = r.params[k];
      params[k] = p >= 0 ? states_[p].x : landmarks_[-1 - p];
    }
    res.resize(r.cost->num_residuals());
    if (!r.cost->Evaluate(params.data(), res.data(), nullptr)) return INFINITY;
    double sq = 0.0;
    for (double v : res) sq += v * v;
    if (r.loss) {
      double rho[3];
      r.loss->Evaluate(sq, rho);
      c += 0.5 * rho[0];
    } else {
      c += 0.5 * sq;
    }
  }
  return c;
}

void WindowSolver::snapshot(std::vector<double>* state_x, std::vector<double>* lm_x) const {
  state_x->clear();
  for (const State& s : states_) state_x->insert(state_x->end(), s.x, s.x + s.ambient);
  lm_x->resize(landmarks_.size());
  for (size_t l = 0; l < landmarks_.size(); ++l) (*lm_x)[l] = *landmarks_[l];
}

void WindowSolver::restore(const std::vector<double>& state_x, const std::vector<double>& lm_x) {
  size_t o = 0;
  for (const State& s : states_) {
    std::copy(state_x.begin() + o, state_x.begin() + o + s.ambient, s.x);
    o += s.ambient;
  }
  for (size_t l = 0; l < landmarks_.size(); ++l) *landmarks_[l] = lm_x[l];
}

// Normal equations of the states (lower triangle of H, and g) and, per landmark, h_ll, g_l
// and its couplings w_l, from the stored residuals and Jacobians.
void WindowSolver::buildNormalEquations(Eigen::MatrixXd* H, Eigen::VectorXd* g) {
  const size_t nl = landmarks_.size();
  couple_.resize(nl);
  hll_.assign(nl, 0.0);
  gl_.assign(nl, 0.0);
  for (auto& c : couple_) c.clear();
  std::vector<const double*> blocks;
  H->setZero();
  g->setZero();
  for (const Residual& r : residuals_) {
    const int m = r.cost->num_residuals();
    Eigen::Map<const Eigen::VectorXd> rv(&res_[r.res_offset], m);
    const double* jp = &jac_[r.jac_offset];
    // Block views in parameter order.
    const size_t np = r.params.size();
    blocks.resize(np);
    const double* jl = nullptr;
    for (size_t k = 0; k < np; ++k) {
      const int p = r.params[k];
      blocks[k] = jp;
      const int t = p >= 0 ? states_[p].tangent : 1;
      if (p < 0) jl = jp;
      jp += static_cast<size_t>(m) * t;
    }
    for (size_t a = 0; a < np; ++a) {
      const int pa = r.params[a];
      if (pa < 0) continue;
      const State& sa = states_[pa];
      Eigen::Map<const RowMat> Ja(blocks[a], m, sa.tangent);
      // Small blocks: coefficient-wise lazy products (Eigen's GEMM path costs more than the
      // arithmetic at these sizes).
      g->segment(sa.offset, sa.tangent).noalias() += Ja.transpose().lazyProduct(rv);
      // Lower triangle only (what the Cholesky reads): block (row >= column).
      for (size_t b = 0; b < np; ++b) {
        const int pb = r.params[b];
        if (pb < 0) continue;
        const State& sb = states_[pb];
        if (sa.offset < sb.offset) continue;
        Eigen::Map<const RowMat> Jb(blocks[b], m, sb.tangent);
        if (m == 2 && sa.tangent == 6 && sb.tangent == 6)  // the visual factors: fixed size
          H->block<6, 6>(sa.offset, sb.offset).noalias() +=
              Eigen::Map<const Eigen::Matrix<double, 2, 6, Eigen::RowMajor>>(blocks[a])
                  .transpose() *
              Eigen::Map<const Eigen::Matrix<double, 2, 6, Eigen::RowMajor>>(blocks[b]);
        else if (m <= 12)
          H->block(sa.offset, sb.offset, sa.tangent, sb.tangent).noalias() +=
              Ja.transpose().lazyProduct(Jb);
        else  // tall blocks (the marginalization prior): the GEMM kernel wins
          H->block(sa.offset, sb.offset, sa.tangent, sb.tangent).noalias() += Ja.transpose() * Jb;
      }
    }
    if (r.landmark >= 0) {
      const int l = r.landmark;
      Eigen::Map<const Eigen::VectorXd> Jl(jl, m);
      hll_[l] += Jl.squaredNorm();
      gl_[l] += Jl.dot(rv);
      for (size_t a = 0; a < np; ++a) {
        const int pa = r.params[a];
        if (pa < 0) continue;
        Eigen::Map<const RowMat> Ja(blocks[a], m, states_[pa].tangent);
        auto it = std::find_if(couple_[l].begin(), couple_[l].end(),
                               [&](const Coupling& c) { return c.state == pa; });
        if (it == couple_[l].end()) {
          couple_[l].push_back({pa, Eigen::VectorXd::Zero(states_[pa].tangent)});
          it = couple_[l].end() - 1;
        }
        it->w.noalias() += Ja.transpose().lazyProduct(Jl);
      }
    }
  }
}

// LM damping diag(H) / radius, landmark elimination and Cholesky (in place in Hd), then
// back-substitution of the landmarks. False when the damped system is not positive definite
// or the step is not finite.
bool WindowSolver::dampedStep(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, double radius,
                              Eigen::MatrixXd* Hd_out, Eigen::VectorXd* dx,
                              std::vector<double>* dl) const {
  const size_t nl = landmarks_.size();
  Eigen::MatrixXd& Hd = *Hd_out;
  Eigen::VectorXd gs = g;
  std::vector<double> hd(nl);
  reduce(H, radius, &Hd, &gs, &hd);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(Hd);
  if (llt.info() != Eigen::Success) return false;
  *dx = -llt.solve(gs);
  if (!dx->allFinite()) return false;
  for (size_t l = 0; l < nl; ++l) {
    double s = gl_[l];
    for (const Coupling& a : couple_[l])
      s += a.w.dot(dx->segment(states_[a.state].offset, states_[a.state].tangent));
    (*dl)[l] = -s / hd[l];
  }
  return true;
}

// The damped (radius finite) or plain (radius infinite) normal equations with the landmarks
// eliminated: *Hd (lower triangle) and *gs, and each landmark's damped h_ll in *hd.
void WindowSolver::reduce(const Eigen::MatrixXd& H, double radius, Eigen::MatrixXd* Hd_out,
                          Eigen::VectorXd* gs_out, std::vector<double>* hd_out) const {
  const int n = dim_;
  const size_t nl = landmarks_.size();
  Eigen::MatrixXd& Hd = *Hd_out;
  Eigen::VectorXd& gs = *gs_out;
  std::vector<double>& hd = *hd_out;
  Hd = H;
  for (int i = 0; i < n; ++i) Hd(i, i) += lmDiagonal(H(i, i)) / radius;
  for (size_t l = 0; l < nl; ++l) {
    hd[l] = hll_[l] + lmDiagonal(hll_[l]) / radius;
    if (std::isinf(radius) && !(hd[l] > 0.0)) continue;  // undamped and unconstrained
    const double inv = 1.0 / hd[l];
    for (const Coupling& a : couple_[l]) {
      const State& sa = states_[a.state];
      gs.segment(sa.offset, sa.tangent).noalias() -= a.w * (gl_[l] * inv);
      for (const Coupling& b : couple_[l]) {
        const State& sb = states_[b.state];
        if (sa.offset < sb.offset) continue;
        if (sa.tangent == 6 && sb.tangent == 6)
          Hd.block<6, 6>(sa.offset, sb.offset).noalias() -=
              (inv * a.w.head<6>()) * b.w.head<6>().transpose();
        else
          Hd.block(sa.offset, sb.offset, sa.tangent, sb.tangent).noalias() -=
              (inv * a.w).lazyProduct(b.w.transpose());
      }
    }
  }
}

bool WindowSolver::marginalCovariance(int first_state, int num_states, Eigen::MatrixXd* cov,
                                      WindowSolverWorkspace* workspace) {
  if (first_state < 0 || num_states < 1 || first_state + num_states > int(states_.size()))
    return false;
  WindowSolverWorkspace local;
  WindowSolverWorkspace& ws = workspace ? *workspace : local;
  ws.H.resize(dim_, dim_);
  ws.Hd.resize(dim_, dim_);
  Eigen::VectorXd g(dim_);
  linearize();
  buildNormalEquations(&ws.H, &g);
  std::vector<double> hd(landmarks_.size());
  reduce(ws.H, std::numeric_limits<double>::infinity(), &ws.Hd, &g, &hd);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(ws.Hd);
  if (llt.info() != Eigen::Success) return false;
  const int off = states_[first_state].offset;
  const State& last = states_[first_state + num_states - 1];
  const int k = last.offset + last.tangent - off;
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(dim_, k);
  E.block(off, 0, k, k).setIdentity();
  const Eigen::MatrixXd X = llt.solve(E);  // the requested columns of the inverse
  *cov = X.block(off, 0, k, k);
  *cov = 0.5 * (*cov + cov->transpose()).eval();
  return cov->allFinite();
}

// The linear model's cost decrease for the step: 1/2 |r + J d|^2 -> -(r.Jd + 1/2 |Jd|^2).
double WindowSolver::modelDecrease(const Eigen::VectorXd& dx, const std::vector<double>& dl) const {
  double model_decrease = 0.0;
  Eigen::VectorXd jd_buf;
  for (const Residual& r : residuals_) {
    const int m = r.cost->num_residuals();
    Eigen::Map<const Eigen::VectorXd> rv(&res_[r.res_offset], m);
    if (jd_buf.size() < m) jd_buf.resize(m);
    auto jd = jd_buf.head(m);
    jd.setZero();
    const double* jp = &jac_[r.jac_offset];
    for (int p : r.params) {
      if (p >= 0) {
        const State& s = states_[p];
        jd.noalias() +=
            Eigen::Map<const RowMat>(jp, m, s.tangent).lazyProduct(dx.segment(s.offset, s.tangent));
        jp += static_cast<size_t>(m) * s.tangent;
      } else {
        jd += Eigen::Map<const Eigen::VectorXd>(jp, m) * dl[-1 - p];
        jp += m;
      }
    }
    model_decrease -= rv.dot(jd) + 0.5 * jd.squaredNorm();
  }
  return model_decrease;
}

void WindowSolver::applyStep(const Eigen::VectorXd& dx, const std::vector<double>& dl) {
  std::vector<double> tmp;
  for (const State& s : states_) {
    if (s.manifold) {
      tmp.resize(s.ambient);
      s.manifold->Plus(s.x, dx.data() + s.offset, tmp.data());
      std::copy(tmp.begin(), tmp.end(), s.x);
    } else {
      for (int i = 0; i < s.tangent; ++i) s.x[i] += dx[s.offset + i];
    }
  }
  for (size_t l = 0; l < dl.size(); ++l) *landmarks_[l] += dl[l];
}

namespace {

double stepNorm(const Eigen::VectorXd& dx, const std::vector<double>& dl) {
  double s = 0;
  for (double v : dl) s += v * v;
  return std::sqrt(dx.squaredNorm() + s);
}

double pointNorm(const std::vector<double>& x0, const std::vector<double>& l0) {
  double x_norm = 0.0;
  for (double v : x0) x_norm += v * v;
  for (double v : l0) x_norm += v * v;
  return std::sqrt(x_norm);
}

}  // namespace

WindowSolverSummary WindowSolver::solve(const WindowSolverOptions& opt,
                                        WindowSolverWorkspace* workspace) {
  const auto t_start = std::chrono::steady_clock::now();
  WindowSolverSummary sum;
  WindowSolverWorkspace local;
  WindowSolverWorkspace& ws = workspace ? *workspace : local;
  ws.H.resize(dim_, dim_);
  ws.Hd.resize(dim_, dim_);
  Eigen::VectorXd g(dim_), dx(dim_);
  std::vector<double> dl(landmarks_.size());
  std::vector<double> x0, l0;

  double cost = linearize();
  sum.initial_cost = cost;
  sum.iterations = 1;
  double radius = opt.initial_trust_region_radius, decrease = 2.0;
  bool relinearize = false, built = false;
  while (sum.iterations <= opt.max_iterations) {
    if (relinearize) {
      cost = linearize();
      relinearize = false;
      built = false;
    }
    const auto t_lin = std::chrono::steady_clock::now();
    if (!built) {
      // Kept across rejected steps: only the damping changes.
      buildNormalEquations(&ws.H, &g);
      built = true;
    }
    bool step_ok = dampedStep(ws.H, g, radius, &ws.Hd, &dx, &dl);
    sum.linear_solver_ms += 1e3 * secondsSince(t_lin);
    ++sum.iterations;

    double model_decrease = 0.0;
    if (step_ok) {
      model_decrease = modelDecrease(dx, dl);
      step_ok = model_decrease > 0.0;
    }
    double new_cost = INFINITY;
    if (step_ok) {
      snapshot(&x0, &l0);
      applyStep(dx, dl);
      new_cost = this->cost();
    }
    const double rho = step_ok ? (cost - new_cost) / model_decrease : -1.0;
    if (step_ok && std::isfinite(new_cost) &&
        std::abs(cost - new_cost) <= opt.function_tolerance * cost) {
      // As Ceres: a candidate that changes the cost by less than the tolerance ends the
      // solve (kept when it is no worse).
      if (new_cost > cost)
        restore(x0, l0);
      else
        cost = new_cost, ++sum.successful_steps;
      sum.converged = true;
      break;
    }
    if (step_ok && std::isfinite(new_cost) && rho > opt.min_relative_decrease) {
      ++sum.successful_steps;
      const double change = cost - new_cost;
      const double tmp = 2.0 * rho - 1.0;
      radius = std::min(radius / std::max(1.0 / 3.0, 1.0 - tmp * tmp * tmp), 1e16);
      decrease = 2.0;
      cost = new_cost;
      relinearize = true;
      if (change <= opt.function_tolerance * (cost + change) ||
          stepNorm(dx, dl) <=
              opt.parameter_tolerance * (pointNorm(x0, l0) + opt.parameter_tolerance)) {
        sum.converged = true;
        break;
      }
    } else {
      if (step_ok) restore(x0, l0);
      radius /= decrease;
      decrease *= 2.0;
      if (radius < 1e-32) break;
    }
    if (secondsSince(t_start) > opt.max_time_s) break;
  }
  sum.final_cost = cost;
  return sum;
}

}  // namespace gvio
