// Estimator: the window's residuals (prior, IMU, bias walk, zero motion, visual with the time
// offset) and the solve with either engine.
#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <queue>

#include "gvio/backend/estimator.hpp"
#include "gvio/backend/estimator_internal.hpp"
#include "gvio/backend/initializer.hpp"
#include "gvio/backend/manifold.hpp"
#include "gvio/backend/window_solver.hpp"

namespace gvio {

std::vector<VisualTerm> Estimator::visualTerms(const Landmark& lm) const {
  std::vector<VisualTerm> out;
  auto h = lm.host->obs.find(lm.id);
  if (h != lm.host->obs.end() && h->second.has_right) out.push_back({lm.host, 1, true, &h->second});
  // The window is in time order: start after the host.
  auto first =
      std::upper_bound(window_.begin(), window_.end(), lm.host->t,
                       [](TimeNs t, const std::unique_ptr<FrameState>& f) { return t < f->t; });
  for (auto fi = first; fi != window_.end(); ++fi) {
    const auto& f = *fi;
    auto it = f->obs.find(lm.id);
    if (it == f->obs.end()) continue;
    out.push_back({f.get(), 0, false, &it->second});
    if (it->second.has_right) out.push_back({f.get(), 1, false, &it->second});
  }
  return out;
}

void Estimator::imageVelocity(const FeatureObservation& o, bool right, Vec2* v0, Vec2* v1) const {
  // The correction moves an observation taken at t + td back to t: the mean velocity over
  // that interval, the velocity at t + td / 2. The backward difference is centred dt/2
  // before the observation, the forward one dt/2 after it: interpolated linearly in time to
  // t + td / 2, v(td) = (b + f) / 2 + td (b - f) / (2 dt) (dt: the smoothed frame interval).
  const Vec2 b = right ? o.vel_right : o.vel_left;
  const Vec2 f = right ? o.fwd_right : o.fwd_left;
  v1->setZero();
  if (!o.has_velocity) {
    *v0 = o.has_forward ? f : Vec2::Zero();
  } else if (!o.has_forward) {
    *v0 = b;
  } else {
    *v0 = 0.5 * (b + f);
    *v1 = (b - f) / (2.0 * frame_dt_);
  }
}

void Estimator::bearingVelocity(const Landmark& lm, Vec3* f0, Vec3* f1) const {
  auto h = lm.host->obs.find(lm.id);
  const bool forward = h != lm.host->obs.end() && h->second.has_forward;
  if (lm.bv_valid && lm.bv_forward == forward && lm.bv_frame_dt == frame_dt_) {
    *f0 = lm.bv_f0;
    *f1 = lm.bv_f1;
    return;
  }
  f0->setZero();
  f1->setZero();
  if (h == lm.host->obs.end()) return;
  Vec2 v0, v1;
  imageVelocity(h->second, false, &v0, &v1);
  // d(unit bearing)/d(pixel) by forward differences of the unprojection (1 ms of motion).
  const double eps = 1e-3;
  auto dir = [&](const Vec2& v, Vec3* out) {
    Vec3 f;
    if (v.squaredNorm() == 0.0 || !rig_.stereo.camera(0).unproject(h->second.uv_left + eps * v, &f))
      return;
    const Vec3 d = (f.normalized() - lm.bearing) / eps;
    if (d.allFinite()) *out = d;
  };
  dir(v0, f0);
  dir(v1, f1);
  lm.bv_valid = true;
  lm.bv_forward = forward;
  lm.bv_frame_dt = frame_dt_;
  lm.bv_f0 = *f0;
  lm.bv_f1 = *f1;
}

ceres::CostFunction* Estimator::makeVisualCost(Landmark& lm, const VisualTerm& v) const {
  const auto& st = rig_.stereo;
  if (cfg_.time_offset_estimate) {
    Vec3 f0, f1;
    bearingVelocity(lm, &f0, &f1);
    const bool right = v.host_right || v.cam == 1;
    Vec2 z0, z1;
    imageVelocity(*v.obs, right, &z0, &z1);
    if (v.host_right)
      return new StereoReprojectionTdFactor(&st.camera(1), st.T_c1_c0(), lm.bearing, f0,
                                            v.obs->uv_right, z0, v.obs->cov_right,
                                            estimatesRightOffset(), f1, z1);
    return new ReprojectionTdFactor(&st.camera(v.cam), st.T_b_c(0), st.T_b_c(v.cam), lm.bearing, f0,
                                    right ? v.obs->uv_right : v.obs->uv_left, z0,
                                    right ? v.obs->cov_right : v.obs->cov_left,
                                    right && estimatesRightOffset(), f1, z1);
  }
  if (v.host_right)
    return new StereoReprojectionFactor(&st.camera(1), st.T_c1_c0(), lm.bearing, v.obs->uv_right,
                                        v.obs->cov_right);
  return new ReprojectionFactor(&st.camera(v.cam), st.T_b_c(0), st.T_b_c(v.cam), lm.bearing,
                                v.cam == 0 ? v.obs->uv_left : v.obs->uv_right,
                                v.cam == 0 ? v.obs->cov_left : v.obs->cov_right);
}

std::vector<double*> Estimator::visualParams(Landmark& lm, const VisualTerm& v) {
  if (cfg_.time_offset_estimate) {
    if (v.host_right && estimatesRightOffset()) return {&lm.inv_depth, &td_.x, &dtr_.x};
    if (v.host_right) return {&lm.inv_depth, &td_.x};
    if (v.cam == 1 && estimatesRightOffset())
      return {lm.host->pose.data(), v.target->pose.data(), &lm.inv_depth, &td_.x, &dtr_.x};
    return {lm.host->pose.data(), v.target->pose.data(), &lm.inv_depth, &td_.x};
  }
  if (v.host_right) return {&lm.inv_depth};
  return {lm.host->pose.data(), v.target->pose.data(), &lm.inv_depth};
}

void Estimator::forEachResidual(bool with_loss, const ResidualSink& add) {
  if (prior_) add(prior_->makeCost(), nullptr, prior_->params());
  for (size_t k = 1; k < window_.size(); ++k) {
    FrameState* a = window_[k - 1].get();
    FrameState* b = window_[k].get();
    add(new ImuFactor(b->imu_from_prev, g_w_), nullptr,
        {a->pose.data(), a->sb.data(), b->pose.data(), b->sb.data()});
    add(new BiasRandomWalkFactor(imu_calib_.gyro_random_walk, imu_calib_.accel_random_walk,
                                 b->imu_from_prev->dt()),
        nullptr, {a->sb.data(), b->sb.data()});
    if (cfg_.zupt_enabled && b->is_static)
      add(new ZeroMotionFactor(cfg_.zupt_sigma_p, cfg_.zupt_sigma_rot, cfg_.zupt_sigma_v), nullptr,
          {a->pose.data(), b->pose.data(), b->sb.data()});
  }
  for (auto& [id, lm] : landmarks_)
    for (const auto& v : visualTerms(lm))
      add(makeVisualCost(lm, v), with_loss ? loss_.get() : nullptr, visualParams(lm, v));
}

void Estimator::buildProblem(ceres::Problem* problem, bool with_loss) {
  for (auto& f : window_) {
    problem->AddParameterBlock(f->pose.data(), kPoseSize, pose_manifold_.get());
    problem->AddParameterBlock(f->sb.data(), kSpeedBiasSize);
  }
  if (cfg_.time_offset_estimate) problem->AddParameterBlock(&td_.x, 1);
  if (estimatesRightOffset()) problem->AddParameterBlock(&dtr_.x, 1);
  forEachResidual(with_loss, [&](ceres::CostFunction* cost, ceres::LossFunction* loss,
                                 const std::vector<double*>& params) {
    problem->AddResidualBlock(cost, loss, params);
  });
}

// The window as a WindowSolver problem: states in window order (pose i is state 2i, its
// speed-bias 2i + 1), then the time offsets; the cost functions go into *owned.
void Estimator::fillWindowSolver(WindowSolver* ws,
                                 std::vector<std::unique_ptr<ceres::CostFunction>>* owned) {
  std::unordered_map<const double*, int> index;
  for (auto& f : window_) {
    index[f->pose.data()] = ws->addState(f->pose.data(), kPoseSize, pose_manifold_.get());
    index[f->sb.data()] = ws->addState(f->sb.data(), kSpeedBiasSize);
  }
  if (cfg_.time_offset_estimate) index[&td_.x] = ws->addState(&td_.x, 1);
  if (estimatesRightOffset()) index[&dtr_.x] = ws->addState(&dtr_.x, 1);
  forEachResidual(true, [&](ceres::CostFunction* cost, ceres::LossFunction* loss,
                            const std::vector<double*>& params) {
    owned->emplace_back(cost);
    std::vector<int> ids;
    for (double* p : params) {
      auto it = index.find(p);
      if (it == index.end()) it = index.emplace(p, -1 - ws->addLandmark(p)).first;  // inv depth
      ids.push_back(it->second);
    }
    ws->addResidual(cost, loss, ids);
  });
}

void Estimator::solveWindow(const SolveLimits& lim) {
  WindowSolver ws;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  fillWindowSolver(&ws, &owned);
  WindowSolverOptions o;
  o.max_iterations = lim.max_iterations;
  o.function_tolerance = cfg_.function_tolerance;
  o.initial_trust_region_radius = cfg_.initial_trust_region_radius;
  o.max_time_s = lim.max_time_s;
  if (lim.converge_fully) {
    o.function_tolerance = 1e-14;
    o.parameter_tolerance = 1e-14;
  }
  if (!solver_ws_) solver_ws_ = std::make_unique<WindowSolverWorkspace>();
  const WindowSolverSummary s = ws.solve(o, solver_ws_.get());
  timers_.add("landmark_elimination", s.linear_solver_ms);
  stats_.last_iterations = s.iterations;
  stats_.last_final_cost = s.final_cost;
}

void Estimator::solve() { solve(SolveLimits{cfg_.max_iterations, cfg_.max_solver_time_s, false}); }

void Estimator::solve(const SolveLimits& lim) {
  ScopedTimer timer(&timers_, "optimization");
  if (cfg_.solver_engine == "gvio") {
    solveWindow(lim);
  } else {
    solveCeres(lim);
  }
  if (cfg_.time_offset_estimate) {
    const double m = cfg_.time_offset_max_abs_s;
    td_.x = std::clamp(td_.x, -m, m);
    dtr_.x = std::clamp(dtr_.x, -m, m);
  }
}

void Estimator::solveCeres(const SolveLimits& lim) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  buildProblem(&problem, true);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& [id, lm] : landmarks_)
    if (problem.HasParameterBlock(&lm.inv_depth)) ordering->AddElementToGroup(&lm.inv_depth, 0);
  for (auto& f : window_) {
    ordering->AddElementToGroup(f->pose.data(), 1);
    ordering->AddElementToGroup(f->sb.data(), 1);
  }
  if (cfg_.time_offset_estimate) ordering->AddElementToGroup(&td_.x, 1);
  if (estimatesRightOffset()) ordering->AddElementToGroup(&dtr_.x, 1);
  ceres::Solver::Options opts;
  opts.minimizer_type = ceres::TRUST_REGION;
  opts.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  opts.linear_solver_type =
      cfg_.linear_solver == "sparse_schur" ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  opts.linear_solver_ordering = ordering;
  opts.max_num_iterations = lim.max_iterations;
  opts.function_tolerance = cfg_.function_tolerance;
  opts.initial_trust_region_radius = cfg_.initial_trust_region_radius;
  opts.max_solver_time_in_seconds = lim.max_time_s;
  opts.num_threads = cfg_.num_threads;
  opts.logging_type = ceres::SILENT;
  opts.dense_linear_algebra_library_type =
      cfg_.dense_backend == "lapack" ? ceres::LAPACK : ceres::EIGEN;
  if (lim.converge_fully) {
    opts.function_tolerance = 1e-14;
    opts.gradient_tolerance = 1e-16;
    opts.parameter_tolerance = 1e-14;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  timers_.add("landmark_elimination", summary.linear_solver_time_in_seconds * 1e3);
  stats_.last_iterations = static_cast<int>(summary.iterations.size());
  stats_.last_final_cost = summary.final_cost;
}

}  // namespace gvio
