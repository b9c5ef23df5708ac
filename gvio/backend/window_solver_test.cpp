// WindowSolver against Ceres' DENSE_SCHUR on the same problem: a small bundle adjustment
// with rotations on a manifold, Euclidean translations, inverse-depth landmarks (eliminated),
// a Cauchy loss with gross outliers and a gauge prior. Both must reach the same minimum.
#include "gvio/backend/window_solver.hpp"

#include <ceres/autodiff_cost_function.h>
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "gvio/backend/factors.hpp"
#include "gvio/backend/manifold.hpp"

namespace gvio {
namespace {

// Camera i at (q_i, t_i) (camera to world) observes the point bearing / rho of camera 0's
// frame (= world): residual = pi(R_i^T (X - t_i)) - z.
struct Projection {
  Eigen::Vector3d bearing;
  Eigen::Vector2d z;
  template <class T>
  bool operator()(const T* q, const T* t, const T* rho, T* r) const {
    const Eigen::Matrix<T, 3, 1> X = bearing.cast<T>() / rho[0];
    const Eigen::Quaternion<T> Q(q[3], q[0], q[1], q[2]);
    const Eigen::Matrix<T, 3, 1> p = Q.conjugate() * (X - Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t));
    r[0] = p.x() / p.z() - T(z.x());
    r[1] = p.y() / p.z() - T(z.y());
    return true;
  }
};

// Host-only observation (as StereoReprojectionFactor): constrains rho alone.
struct DepthObs {
  double rho0;
  template <class T>
  bool operator()(const T* rho, T* r) const {
    r[0] = T(10.0) * (rho[0] - T(rho0));
    return true;
  }
};

struct Prior {
  Eigen::Matrix<double, 7, 1> x0;
  template <class T>
  bool operator()(const T* q, const T* t, T* r) const {
    for (int i = 0; i < 4; ++i) r[i] = T(1e3) * (q[i] - T(x0[i]));
    for (int i = 0; i < 3; ++i) r[4 + i] = T(1e3) * (t[i] - T(x0[4 + i]));
    return true;
  }
};

struct Problem {
  int cams = 5, points = 60;
  std::vector<std::array<double, 4>> q;
  std::vector<std::array<double, 3>> t;
  std::vector<double> rho;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  struct Res {
    ceres::CostFunction* cost;
    bool robust;
    std::vector<int> params;  // state indices: q_i = 2i, t_i = 2i+1; landmark -1-j
  };
  std::vector<Res> res;

  explicit Problem(unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    std::vector<Eigen::Quaterniond> Qt;
    std::vector<Eigen::Vector3d> Tt;
    for (int i = 0; i < cams; ++i) {
      Qt.push_back(i == 0 ? Eigen::Quaterniond::Identity()
                          : Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(0.2, 1, 0.1).normalized())));
      Tt.push_back(Eigen::Vector3d(0.3 * i, 0.05 * i, 0.02 * i));
    }
    for (int i = 0; i < cams; ++i) {
      // Perturbed initial guesses (the first camera is held by the prior).
      Eigen::Quaterniond Qi = Qt[i];
      Eigen::Vector3d Ti = Tt[i];
      if (i > 0) {
        Qi = Qi * Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()));
        Ti += 0.02 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      }
      q.push_back({Qi.x(), Qi.y(), Qi.z(), Qi.w()});
      t.push_back({Ti.x(), Ti.y(), Ti.z()});
    }
    Prior pr;
    pr.x0 << 0, 0, 0, 1, 0, 0, 0;
    costs.emplace_back(new ceres::AutoDiffCostFunction<Prior, 7, 4, 3>(new Prior(pr)));
    res.push_back({costs.back().get(), false, {0, 1}});
    std::uniform_real_distribution<double> u(-1.0, 1.0), d(2.0, 8.0);
    for (int j = 0; j < points; ++j) {
      const Eigen::Vector3d b = Eigen::Vector3d(0.6 * u(rng), 0.4 * u(rng), 1.0).normalized();
      const double depth = d(rng);
      rho.push_back(1.0 / depth * (1.0 + 0.05 * n(rng)));
      const Eigen::Vector3d X = b * depth;
      costs.emplace_back(new ceres::AutoDiffCostFunction<DepthObs, 1, 1>(new DepthObs{1.0 / depth}));
      res.push_back({costs.back().get(), false, {-1 - j}});
      for (int i = 1; i < cams; ++i) {
        const Eigen::Vector3d p = Qt[i].conjugate() * (X - Tt[i]);
        Eigen::Vector2d z(p.x() / p.z(), p.y() / p.z());
        z += 0.001 * Eigen::Vector2d(n(rng), n(rng));
        if ((j * cams + i) % 37 == 0) z += Eigen::Vector2d(0.1, -0.08);  // gross outliers
        costs.emplace_back(new ceres::AutoDiffCostFunction<Projection, 2, 4, 3, 1>(new Projection{b, z}));
        res.push_back({costs.back().get(), true, {2 * i, 2 * i + 1, -1 - j}});
      }
    }
  }
  double* state(int k) { return k % 2 == 0 ? q[k / 2].data() : t[k / 2].data(); }
};

TEST(WindowSolver, ReachesCeresDenseSchurMinimumWithManifoldsLandmarksAndCauchy) {
  Problem a(3), b(3);
  ceres::EigenQuaternionManifold quat;
  ceres::CauchyLoss cauchy(0.002);

  // Ceres, landmarks eliminated first.
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem cp(po);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int i = 0; i < a.cams; ++i) {
    cp.AddParameterBlock(a.q[i].data(), 4, &quat);
    cp.AddParameterBlock(a.t[i].data(), 3);
    ordering->AddElementToGroup(a.q[i].data(), 1);
    ordering->AddElementToGroup(a.t[i].data(), 1);
  }
  for (int j = 0; j < a.points; ++j) ordering->AddElementToGroup(&a.rho[j], 0);
  for (const auto& r : a.res) {
    std::vector<double*> ps;
    for (int p : r.params) ps.push_back(p >= 0 ? a.state(p) : &a.rho[-1 - p]);
    cp.AddResidualBlock(r.cost, r.robust ? &cauchy : nullptr, ps);
  }
  ceres::Solver::Options opts;
  opts.linear_solver_type = ceres::DENSE_SCHUR;
  opts.linear_solver_ordering = ordering;
  opts.max_num_iterations = 50;
  opts.function_tolerance = 1e-14;
  opts.parameter_tolerance = 1e-14;
  opts.gradient_tolerance = 1e-16;
  ceres::Solver::Summary cs;
  ceres::Solve(opts, &cp, &cs);

  WindowSolver ws;
  for (int i = 0; i < b.cams; ++i) {
    ws.addState(b.q[i].data(), 4, &quat);
    ws.addState(b.t[i].data(), 3);
  }
  for (int j = 0; j < b.points; ++j) ws.addLandmark(&b.rho[j]);
  for (const auto& r : b.res) ws.addResidual(r.cost, r.robust ? &cauchy : nullptr, r.params);
  WindowSolverOptions wo;
  wo.max_iterations = 50;
  wo.function_tolerance = 1e-14;
  wo.parameter_tolerance = 1e-14;
  const WindowSolverSummary s = ws.solve(wo);
  std::printf("ceres: %.9g -> %.9g in %zu iterations; gvio: %.9g -> %.9g in %d iterations\n",
              cs.initial_cost, cs.final_cost, cs.iterations.size(), s.initial_cost, s.final_cost,
              s.iterations);
  EXPECT_NEAR(s.initial_cost, cs.initial_cost, 1e-9 * cs.initial_cost);
  EXPECT_LT(s.final_cost, 1e-3 * s.initial_cost);
  EXPECT_NEAR(s.final_cost, cs.final_cost, 1e-6 * cs.final_cost);
  EXPECT_NEAR(ws.cost(), s.final_cost, 1e-12 * s.final_cost);
  double max_dq = 0, max_dt = 0, max_drho = 0;
  for (int i = 0; i < a.cams; ++i)
    for (int k = 0; k < 4; ++k) {
      max_dq = std::max(max_dq, std::abs(a.q[i][k] - b.q[i][k]));
      if (k < 3) max_dt = std::max(max_dt, std::abs(a.t[i][k] - b.t[i][k]));
    }
  for (int j = 0; j < a.points; ++j) max_drho = std::max(max_drho, std::abs(a.rho[j] - b.rho[j]));
  std::printf("max |difference|: quaternion %.2e, translation %.2e, inverse depth %.2e\n", max_dq,
              max_dt, max_drho);
  EXPECT_LT(max_dq, 1e-7);
  EXPECT_LT(max_dt, 1e-7);
  EXPECT_LT(max_drho, 1e-7);
}

TEST(WindowSolver, RejectsMalformedResiduals) {
  Problem p(1);
  WindowSolver ws;
  ceres::EigenQuaternionManifold quat;
  ws.addState(p.q[0].data(), 4, &quat);
  ws.addState(p.t[0].data(), 3);
  ws.addLandmark(&p.rho[0]);
  EXPECT_THROW(ws.addState(p.q[1].data(), 3, &quat), std::invalid_argument);  // size mismatch
  EXPECT_THROW(ws.addResidual(p.res[0].cost, nullptr, {0}), std::invalid_argument);  // count
  EXPECT_THROW(ws.addResidual(p.res[0].cost, nullptr, {1, 0}), std::invalid_argument);  // sizes
  EXPECT_THROW(ws.addResidual(p.res[2].cost, nullptr, {0, 1, -2}), std::invalid_argument);
  EXPECT_NO_THROW(ws.addResidual(p.res[2].cost, nullptr, {0, 1, -1}));
}

}  // namespace
}  // namespace gvio
