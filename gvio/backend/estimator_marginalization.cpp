// Estimator: marginalization of the oldest keyframe (Schur complement, FEJ), outlier
// rejection and the latest pose's covariance.
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Sparse>
#include <map>

#include "gvio/backend/estimator.hpp"
#include "gvio/backend/estimator_internal.hpp"
#include "gvio/backend/manifold.hpp"
#include "gvio/backend/marginalization.hpp"
#include "gvio/backend/window_solver.hpp"

namespace gvio {
namespace {

// A variable block of the marginalization system.
struct MargVar {
  double* ptr = nullptr;
  int ambient = 0;
  int tangent = 0;
  int offset = 0;          // tangent offset in H
  std::vector<double> x0;  // linearization point
  Estimator::FrameState* frame = nullptr;
  bool is_pose = false;
};

struct MargFactor {
  std::unique_ptr<ceres::CostFunction> cost;
  std::vector<double*> params;
  bool robust = false;
};

using RowMatX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace

// The system being marginalized: the variables to remove first (the oldest state and the
// landmarks it hosts: vars[0, num_marg)), then its blanket, and the factors joining them.
struct Estimator::MargProblem {
  std::vector<MargVar> vars;
  std::map<double*, size_t> index;
  std::vector<MargFactor> factors;
  size_t num_marg = 0;
  int dim = 0, marg_dim = 0;  // tangent dimensions: all, removed
  const MargVar& var(double* p) const { return vars[index.at(p)]; }
  void addFactor(ceres::CostFunction* c, std::vector<double*> p, bool robust) {
    factors.push_back({std::unique_ptr<ceres::CostFunction>(c), std::move(p), robust});
  }
};

void Estimator::rejectOutliers() {
  std::vector<int64_t> bad_landmarks;
  const SE3& T_b_c0 = rig_.stereo.T_b_c(0);
  for (auto& [id, lm] : landmarks_) {
    if (!(lm.inv_depth > 1.0 / (10.0 * cfg_.lm_max_depth)) ||
        !(lm.inv_depth < 2.0 / cfg_.lm_min_depth)) {
      bad_landmarks.push_back(id);
      continue;
    }
    const Vec3 p_w =
        poseFromParams(lm.host->pose.data()) * (T_b_c0 * Vec3(lm.bearing / lm.inv_depth));
    bool behind = false;
    const std::vector<VisualTerm> terms = visualTerms(lm);
    for (const auto& v : terms) {
      const SE3 T_w_c = poseFromParams(v.target->pose.data()) * rig_.stereo.T_b_c(v.cam);
      if ((T_w_c.inverse() * p_w).z() < 0.05) behind = true;
    }
    if (behind) {
      bad_landmarks.push_back(id);
      continue;
    }
    // Each observation is tested once, after the first solve that includes it (when its frame
    // is the newest): repeating a 95% test every frame would discard good data at 5% a frame.
    for (const auto& v : terms) {
      if (v.target != window_.back().get()) continue;
      std::unique_ptr<ceres::CostFunction> c(makeVisualCost(lm, v));
      const std::vector<double*> p = visualParams(lm, v);
      Vec2 r;
      c->Evaluate(p.data(), r.data(), nullptr);
      if (r.squaredNorm() <= cfg_.outlier_chi2) continue;
      ++stats_.outliers_dropped;
      if (v.host_right) {
        bad_landmarks.push_back(id);  // the stereo pair that defined it disagrees
        break;
      }
      auto& o = v.target->obs.at(id);
      if (v.cam == 1) {
        o.has_right = false;
      } else {
        o.has_right = false;  // left failed: drop the whole observation
        v.target->obs.erase(id);
        break;  // terms now reference an erased observation: re-check next frame
      }
    }
  }
  for (int64_t id : bad_landmarks) {
    if (landmarks_.erase(id)) ++stats_.landmarks_dropped;
  }
}

void Estimator::addMargVar(MargProblem* mp, double* ptr, FrameState* frame, bool is_pose,
                           int ambient) const {
  if (mp->index.count(ptr)) return;
  MargVar v;
  v.ptr = ptr;
  v.ambient = ambient;
  v.tangent = is_pose ? kPoseDof : ambient;
  v.frame = frame;
  v.is_pose = is_pose;
  // First-estimate Jacobians: a block already in the prior keeps its linearization point.
  if (!cfg_.marg_fej) {
    v.x0.assign(ptr, ptr + ambient);
  } else if (const ScalarState* st = scalarState(ptr); st && st->has_fej) {
    v.x0 = {st->fej};
  } else if (frame && is_pose && frame->has_fej_pose)
    v.x0.assign(frame->fej_pose.begin(), frame->fej_pose.end());
  else if (frame && !is_pose && frame->has_fej_sb)
    v.x0.assign(frame->fej_sb.begin(), frame->fej_sb.end());
  else
    v.x0.assign(ptr, ptr + ambient);
  mp->index[ptr] = mp->vars.size();
  mp->vars.push_back(std::move(v));
}

std::vector<int64_t> Estimator::collectMargProblem(MargProblem* mp) {
  FrameState* m = window_[0].get();
  FrameState* n1 = window_[1].get();
  // Variables to remove first: the oldest state and the landmarks it hosts.
  addMargVar(mp, m->pose.data(), m, true, kPoseSize);
  addMargVar(mp, m->sb.data(), m, false, kSpeedBiasSize);
  std::vector<int64_t> hosted;
  for (auto& [id, lm] : landmarks_)
    if (lm.host == m) {
      hosted.push_back(id);
      addMargVar(mp, &lm.inv_depth, nullptr, false, 1);
    }
  mp->num_marg = mp->vars.size();

  mp->addFactor(new ImuFactor(n1->imu_from_prev, g_w_),
                {m->pose.data(), m->sb.data(), n1->pose.data(), n1->sb.data()}, false);
  mp->addFactor(new BiasRandomWalkFactor(imu_calib_.gyro_random_walk, imu_calib_.accel_random_walk,
                                         n1->imu_from_prev->dt()),
                {m->sb.data(), n1->sb.data()}, false);
  if (cfg_.zupt_enabled && n1->is_static)
    mp->addFactor(new ZeroMotionFactor(cfg_.zupt_sigma_p, cfg_.zupt_sigma_rot, cfg_.zupt_sigma_v),
                  {m->pose.data(), n1->pose.data(), n1->sb.data()}, false);
  // Visual factors of the hosted landmarks; only keyframe targets enter the prior (recent
  // non-keyframes will be dropped, and the prior must not reference them).
  for (int64_t id : hosted) {
    Landmark& lm = landmarks_.at(id);
    for (const auto& v : visualTerms(lm)) {
      if (!v.host_right && !v.target->keyframe) continue;
      mp->addFactor(makeVisualCost(lm, v), visualParams(lm, v), true);
    }
  }
  if (prior_) mp->addFactor(prior_->makeCost(), prior_->params(), false);
  // Blanket variables, in order of appearance.
  for (const auto& f : mp->factors)
    for (double* p : f.params) {
      if (mp->index.count(p)) continue;
      if (scalarState(p)) {
        addMargVar(mp, p, nullptr, false, 1);
        continue;
      }
      FrameState* owner = nullptr;
      bool is_pose = false;
      for (auto& w : window_) {
        if (p == w->pose.data()) owner = w.get(), is_pose = true;
        if (p == w->sb.data()) owner = w.get();
      }
      addMargVar(mp, p, owner, is_pose, is_pose ? kPoseSize : kSpeedBiasSize);
    }
  for (size_t i = 0; i < mp->vars.size(); ++i) {
    mp->vars[i].offset = mp->dim;
    mp->dim += mp->vars[i].tangent;
    if (i < mp->num_marg) mp->marg_dim = mp->dim;
  }
  return hosted;
}

// One factor of the Gauss-Newton system: tangent Jacobians Jt at x0 (FEJ), residual at the
// current estimate moved to x0 to first order: r0 = r(x) - J (x (-) x0); robust factors
// weighted by the loss at the current residual.
void Estimator::linearizeMargFactor(const MargProblem& mp, size_t factor,
                                    std::vector<Eigen::MatrixXd>* Jt, Eigen::VectorXd* r0) const {
  const MargFactor& f = mp.factors[factor];
  const int nr = f.cost->num_residuals();
  const size_t nb = f.params.size();
  std::vector<double*> lin(nb);
  std::vector<std::vector<double>> lin_store(nb);
  for (size_t k = 0; k < nb; ++k) {
    lin_store[k] = mp.var(f.params[k]).x0;
    lin[k] = lin_store[k].data();
  }
  std::vector<RowMatX> Jamb(nb);
  std::vector<double*> jac(nb);
  for (size_t k = 0; k < nb; ++k) {
    Jamb[k].resize(nr, mp.var(f.params[k]).ambient);
    jac[k] = Jamb[k].data();
  }
  Eigen::VectorXd r_lin(nr), r_cur(nr);
  f.cost->Evaluate(lin.data(), r_lin.data(), jac.data());
  f.cost->Evaluate(f.params.data(), r_cur.data(), nullptr);
  Jt->assign(nb, Eigen::MatrixXd());
  *r0 = r_cur;
  for (size_t k = 0; k < nb; ++k) {
    const MargVar& v = mp.var(f.params[k]);
    Eigen::VectorXd dx;
    if (v.is_pose) {
      Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
      pose_manifold_->PlusJacobian(v.x0.data(), P.data());
      (*Jt)[k] = Jamb[k] * P;
      dx = poseMinus(v.ptr, v.x0.data());
    } else {
      (*Jt)[k] = Jamb[k];
      dx = Eigen::Map<const Eigen::VectorXd>(v.ptr, v.ambient) -
           Eigen::Map<const Eigen::VectorXd>(v.x0.data(), v.ambient);
    }
    *r0 -= (*Jt)[k] * dx;
  }
  if (f.robust) {
    const double w = robustWeight(*loss_, r_cur.squaredNorm());
    for (auto& J : *Jt) J *= w;
    *r0 *= w;
  }
}

namespace {

// The hosted landmarks first, exactly: each visual factor has one landmark, so their block of
// H is diagonal and their Schur complement costs one outer product per landmark. Then the
// ns-dim state by marginalizeDense (eigen decompositions of the state and blanket dims only).
DensePrior marginalizeStateAndLandmarks(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int ns,
                                        int nl, double eigen_threshold) {
  const int dim = static_cast<int>(H.rows());
  const int nk = dim - nl;
  auto keep = [&](int i) { return i < ns ? i : i + nl; };  // index in H of kept row i
  Eigen::VectorXd dinv(nl);
  const double dmax = nl > 0 ? H.diagonal().segment(ns, nl).maxCoeff() : 0.0;
  for (int j = 0; j < nl; ++j) {
    const double d = H(ns + j, ns + j);
    dinv[j] = d > 1e-12 * dmax && d > 0.0 ? 1.0 / d : 0.0;  // no information: nothing to move
  }
  Eigen::MatrixXd Hkl(nk, nl);
  Eigen::MatrixXd Hk(nk, nk);
  Eigen::VectorXd bk(nk);
  for (int i = 0; i < nk; ++i) {
    Hkl.row(i) = H.row(keep(i)).segment(ns, nl);
    bk[i] = b[keep(i)];
    for (int j = 0; j < nk; ++j) Hk(i, j) = H(keep(i), keep(j));
  }
  const Eigen::MatrixXd HklD = Hkl * dinv.asDiagonal();
  Hk.noalias() -= HklD * Hkl.transpose();
  bk.noalias() -= HklD * b.segment(ns, nl);
  return marginalizeDense(Hk, bk, ns, eigen_threshold);
}

}  // namespace

void Estimator::installPrior(MargProblem* mp, const DensePrior& dp) {
  auto prior = std::make_unique<Prior>();
  for (size_t i = mp->num_marg; i < mp->vars.size(); ++i) {
    MargVar& v = mp->vars[i];
    prior->x_bar.push_back(v.x0);
    if (ScalarState* st = scalarState(v.ptr)) {
      prior->blocks.push_back({nullptr, false, v.ptr});
      if (!st->has_fej) st->has_fej = true, st->fej = v.x0[0];
      continue;
    }
    prior->blocks.push_back({v.frame, v.is_pose});
    if (v.is_pose && !v.frame->has_fej_pose) {
      v.frame->has_fej_pose = true;
      std::copy(v.x0.begin(), v.x0.end(), v.frame->fej_pose.begin());
    }
    if (!v.is_pose && !v.frame->has_fej_sb) {
      v.frame->has_fej_sb = true;
      std::copy(v.x0.begin(), v.x0.end(), v.frame->fej_sb.begin());
    }
  }
  prior->r = dp.r;
  prior->J = dp.J;
  prior_ = dp.rank > 0 ? std::move(prior) : nullptr;
  stats_.prior_dim = dp.dim;
  stats_.prior_rank = dp.rank;
  stats_.prior_condition = dp.condition;
  stats_.prior_max_condition = std::max(stats_.prior_max_condition, dp.condition);
  ++stats_.marginalizations;
}

void Estimator::marginalizeOldest() {
  ScopedTimer timer(&timers_, "marginalization");
  MargProblem mp;
  const std::vector<int64_t> hosted = collectMargProblem(&mp);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(mp.dim, mp.dim);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(mp.dim);
  std::vector<Eigen::MatrixXd> Jt;
  Eigen::VectorXd r0;
  for (size_t k = 0; k < mp.factors.size(); ++k) {
    const MargFactor& f = mp.factors[k];
    linearizeMargFactor(mp, k, &Jt, &r0);
    // Accumulate block by block (a factor touches few blocks of the dense system).
    const size_t nb = f.params.size();
    for (size_t a = 0; a < nb; ++a) {
      const MargVar& va = mp.var(f.params[a]);
      b.segment(va.offset, va.tangent).noalias() += Jt[a].transpose() * r0;
      for (size_t c = 0; c < nb; ++c) {
        const MargVar& vc = mp.var(f.params[c]);
        H.block(va.offset, vc.offset, va.tangent, vc.tangent).noalias() +=
            Jt[a].transpose() * Jt[c];
      }
    }
  }
  const int ns = kPoseDof + kSpeedBiasSize;  // vars 0, 1: the state; then the landmarks
  installPrior(&mp,
               marginalizeStateAndLandmarks(H, b, ns, mp.marg_dim - ns, cfg_.marg_eigen_threshold));
  for (int64_t id : hosted) landmarks_.erase(id);
  // Observations of other landmarks by the removed frame are dropped with it.
  window_.pop_front();
  window_.front()->imu_from_prev.reset();
}

bool Estimator::latestPoseCovariance(Eigen::Matrix<double, 6, 6>* cov) {
  if (!initialized_ || window_.empty()) return false;
  if (cfg_.solver_engine != "gvio") return poseCovarianceCeres(cov);
  ScopedTimer timer(&timers_, "pose_covariance");
  WindowSolver ws;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  fillWindowSolver(&ws, &owned);
  if (!solver_ws_) solver_ws_ = std::make_unique<WindowSolverWorkspace>();
  Eigen::MatrixXd C;
  if (!ws.marginalCovariance(2 * (int(window_.size()) - 1), 1, &C, solver_ws_.get())) return false;
  *cov = C;
  return true;
}

// The same from Ceres' Jacobian (backend.solver.engine = ceres, and the reference of
// Estimator.FastPoseCovarianceEqualsTheCeresOne).
bool Estimator::poseCovarianceCeres(Eigen::Matrix<double, 6, 6>* cov) {
  if (!initialized_ || window_.empty()) return false;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  buildProblem(&problem, true);
  // Landmarks first (each 1-dim, mutually independent: their Hessian block is diagonal).
  ceres::Problem::EvaluateOptions eo;
  int nl = 0;
  for (auto& [id, lm] : landmarks_)
    if (problem.HasParameterBlock(&lm.inv_depth)) {
      eo.parameter_blocks.push_back(&lm.inv_depth);
      ++nl;
    }
  // The time offsets are states too (their uncertainty widens the pose's); the latest
  // frame's blocks stay the last 15 columns.
  if (cfg_.time_offset_estimate) eo.parameter_blocks.push_back(&td_.x);
  if (estimatesRightOffset()) eo.parameter_blocks.push_back(&dtr_.x);
  for (auto& f : window_) {
    eo.parameter_blocks.push_back(f->pose.data());
    eo.parameter_blocks.push_back(f->sb.data());
  }
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs)) return false;
  Eigen::SparseMatrix<double, Eigen::RowMajor> J(crs.num_rows, crs.num_cols);
  std::vector<Eigen::Triplet<double>> trip;
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k)
      trip.emplace_back(r, crs.cols[k], crs.values[k]);
  J.setFromTriplets(trip.begin(), trip.end());
  const Eigen::MatrixXd H = Eigen::MatrixXd(J.transpose() * J);
  const int ns = crs.num_cols - nl;
  Eigen::MatrixXd Hs = H.bottomRightCorner(ns, ns);
  const Eigen::MatrixXd Hsl = H.bottomLeftCorner(ns, nl);
  Eigen::VectorXd dinv(nl);
  for (int i = 0; i < nl; ++i) dinv[i] = H(i, i) > 0 ? 1.0 / H(i, i) : 0.0;
  Hs -= Hsl * dinv.asDiagonal() * Hsl.transpose();
  // Only the latest state's columns of the inverse are needed.
  Eigen::LDLT<Eigen::MatrixXd> ldlt(Hs);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd E = Eigen::MatrixXd::Identity(ns, ns).rightCols(15);
  const Eigen::MatrixXd C = ldlt.solve(E);
  *cov = C.block<6, 6>(ns - 15, 0);
  *cov = 0.5 * (*cov + cov->transpose());
  return cov->allFinite();
}

}  // namespace gvio
