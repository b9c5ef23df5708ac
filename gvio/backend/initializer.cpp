#include "gvio/backend/initializer.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "gvio/backend/factors.hpp"
#include "gvio/backend/manifold.hpp"
#include "gvio/core/triangulation.hpp"
#include "gvio/core/umeyama.hpp"

namespace gvio {

Mat3 removeYaw(const Mat3& R) {
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::AngleAxisd(-yaw, Vec3::UnitZ()).toRotationMatrix() * R;
}

Mat3 gravityAlignedRotation(const Vec3& accel_b) {
  const Mat3 R0 = Quat::FromTwoVectors(accel_b.normalized(), Vec3::UnitZ()).toRotationMatrix();
  return removeYaw(R0);
}

StandstillResult detectStandstill(const std::vector<ImuSample>& samples, double max_gyro_std,
                                  double max_accel_std) {
  StandstillResult res;
  if (samples.size() < 10) return res;
  const double n = static_cast<double>(samples.size());
  Vec3 sg = Vec3::Zero(), sa = Vec3::Zero();
  for (const auto& s : samples) {
    sg += s.gyro;
    sa += s.accel;
  }
  res.mean_gyro = sg / n;
  res.mean_accel = sa / n;
  Vec3 vg = Vec3::Zero(), va = Vec3::Zero();
  for (const auto& s : samples) {
    vg += (s.gyro - res.mean_gyro).cwiseAbs2();
    va += (s.accel - res.mean_accel).cwiseAbs2();
  }
  res.gyro_std = std::sqrt(vg.maxCoeff() / (n - 1.0));
  res.accel_std = std::sqrt(va.maxCoeff() / (n - 1.0));
  res.ok = res.gyro_std < max_gyro_std && res.accel_std < max_accel_std;
  res.R_w_b = gravityAlignedRotation(res.mean_accel);
  return res;
}

namespace {

double medianOf(std::vector<double>* d) {
  if (d->empty()) return 0.0;
  const auto mid = d->begin() + static_cast<long>(d->size() / 2);
  std::nth_element(d->begin(), mid, d->end());
  return *mid;
}

}  // namespace

double medianImageMotionPx(const std::unordered_map<int64_t, FeatureObservation>& a,
                           const std::unordered_map<int64_t, FeatureObservation>& b, int* shared) {
  std::vector<double> d;
  d.reserve(b.size());
  for (const auto& [id, o] : b) {
    auto it = a.find(id);
    if (it != a.end()) d.push_back((o.uv_left - it->second.uv_left).norm());
  }
  if (shared) *shared = static_cast<int>(d.size());
  return medianOf(&d);
}

double medianImageMotionPx(const FrameObservations& a, const FrameObservations& b, int* shared) {
  std::unordered_map<int64_t, Vec2> uv0;
  for (const auto& o : a.features) uv0[o.id] = o.uv_left;
  std::vector<double> d;
  for (const auto& o : b.features) {
    auto it = uv0.find(o.id);
    if (it != uv0.end()) d.push_back((o.uv_left - it->second).norm());
  }
  if (shared) *shared = static_cast<int>(d.size());
  return medianOf(&d);
}

bool triangulateObservation(const StereoCalibration& stereo, const FeatureObservation& obs,
                            Vec3* bearing_c0, double* depth, double max_err_px) {
  if (!obs.has_right) return false;
  Vec3 f0, f1;
  if (!stereo.camera(0).unproject(obs.uv_left, &f0)) return false;
  if (!stereo.camera(1).unproject(obs.uv_right, &f1)) return false;
  double s0 = 0.0, s1 = 0.0;
  if (!closestRayPoints(stereo.T_c1_c0().inverse(), f0, f1, &s0, &s1)) return false;
  if (!(s0 > 0.0) || !(s1 > 0.0)) return false;
  Vec2 uv;
  if (!stereo.camera(1).project(stereo.T_c1_c0() * (s0 * f0), &uv)) return false;
  if ((uv - obs.uv_right).norm() > max_err_px) return false;
  *bearing_c0 = f0;
  *depth = s0;
  return true;
}

SE3 alignPoints(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                const std::vector<double>& w) {
  const Sim3Transform T = umeyamaAlignment(b, a, w, false);
  return SE3(T.R, T.t);
}

namespace {

struct StereoPoint {
  Vec3 bearing;
  double depth;
};

std::map<int64_t, StereoPoint> triangulateFrame(const StereoCalibration& stereo,
                                                const FrameObservations& f, double max_err) {
  std::map<int64_t, StereoPoint> out;
  for (const auto& o : f.features) {
    StereoPoint p;
    if (triangulateObservation(stereo, o, &p.bearing, &p.depth, max_err)) out[o.id] = p;
  }
  return out;
}

// Relative camera motion T_c(a)_c(b) from the points both frames triangulated.
bool relativeCameraPose(const std::map<int64_t, StereoPoint>& pa,
                        const std::map<int64_t, StereoPoint>& pb, int min_features, SE3* T) {
  std::vector<Vec3> a, b;
  std::vector<double> w;
  for (const auto& [id, p] : pb) {
    auto it = pa.find(id);
    if (it == pa.end()) continue;
    a.push_back(it->second.bearing * it->second.depth);
    b.push_back(p.bearing * p.depth);
    // Stereo depth error grows with depth^2: down-weight far points.
    w.push_back(1.0 / std::max(0.25, a.back().squaredNorm()));
  }
  if (static_cast<int>(a.size()) < min_features) return false;
  *T = alignPoints(a, b, w);
  // One trimming pass: drop points beyond 3x the median residual.
  std::vector<double> res(a.size());
  for (size_t i = 0; i < a.size(); ++i) res[i] = (a[i] - *T * b[i]).norm();
  std::vector<double> sorted = res;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double thr = std::max(3.0 * sorted[sorted.size() / 2], 0.01);
  for (size_t i = 0; i < a.size(); ++i)
    if (res[i] > thr) w[i] = 0.0;
  *T = alignPoints(a, b, w);
  return true;
}

}  // namespace

bool estimateStereoPoses(const StereoCalibration& stereo,
                         const std::vector<FrameObservations>& frames, int min_features,
                         double max_err_px, std::vector<SE3>* T_b0_bk) {
  const size_t n = frames.size();
  std::vector<std::map<int64_t, StereoPoint>> pts(n);
  for (size_t k = 0; k < n; ++k) pts[k] = triangulateFrame(stereo, frames[k], max_err_px);
  const SE3& T_b_c0 = stereo.T_b_c(0);
  std::vector<std::array<double, 7>> poses(n);
  SE3 T = SE3::identity();
  poseToParams(T, poses[0].data());
  for (size_t k = 1; k < n; ++k) {
    SE3 T_ca_cb;
    if (!relativeCameraPose(pts[k - 1], pts[k], min_features, &T_ca_cb)) return false;
    T = T * (T_b_c0 * T_ca_cb * T_b_c0.inverse());
    poseToParams(T, poses[k].data());
  }
  // Vision-only bundle adjustment, landmarks hosted in their first triangulating frame.
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  PoseManifold manifold;
  ceres::CauchyLoss loss(1.0);
  for (size_t k = 0; k < n; ++k) problem.AddParameterBlock(poses[k].data(), 7, &manifold);
  problem.SetParameterBlockConstant(poses[0].data());
  std::map<int64_t, std::pair<size_t, double>> hosts;  // id -> (host frame, inverse depth)
  for (size_t k = 0; k < n; ++k)
    for (const auto& [id, p] : pts[k])
      if (!hosts.count(id)) hosts[id] = {k, 1.0 / p.depth};
  const Mat2 cov = Mat2::Identity();
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (auto& [id, h] : hosts) {
    const size_t host = h.first;
    const Vec3 f = pts[host].at(id).bearing;
    double* rho = &h.second;
    for (const auto& o : frames[host].features) {
      if (o.id != id) continue;
      problem.AddResidualBlock(
          new StereoReprojectionFactor(&stereo.camera(1), stereo.T_c1_c0(), f, o.uv_right, cov),
          &loss, rho);
    }
    for (size_t k = host + 1; k < n; ++k) {
      for (const auto& o : frames[k].features) {
        if (o.id != id) continue;
        for (int c = 0; c < (o.has_right ? 2 : 1); ++c) {
          problem.AddResidualBlock(
              new ReprojectionFactor(&stereo.camera(c), T_b_c0, stereo.T_b_c(c), f,
                                     c == 0 ? o.uv_left : o.uv_right, cov),
              &loss, poses[host].data(), poses[k].data(), rho);
        }
      }
    }
    ordering->AddElementToGroup(rho, 0);
  }
  for (size_t k = 0; k < n; ++k) ordering->AddElementToGroup(poses[k].data(), 1);
  ceres::Solver::Options opts;
  opts.linear_solver_type = ceres::DENSE_SCHUR;
  opts.linear_solver_ordering.reset(ordering);
  opts.max_num_iterations = 10;
  opts.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  T_b0_bk->resize(n);
  for (size_t k = 0; k < n; ++k) (*T_b0_bk)[k] = poseFromParams(poses[k].data());
  return summary.IsSolutionUsable();
}

Vec3 solveGyroBias(const std::vector<SE3>& T_b0_bk, std::vector<ImuPreintegrator>* preints) {
  Vec3 bg = preints->empty() ? Vec3::Zero() : preints->front().biasG();
  for (int iter = 0; iter < 3; ++iter) {
    Mat3 H = Mat3::Zero();
    Vec3 b = Vec3::Zero();
    for (size_t k = 0; k < preints->size(); ++k) {
      const auto& pi = (*preints)[k];
      const Mat3 R_ij = T_b0_bk[k].rotation().transpose() * T_b0_bk[k + 1].rotation();
      const Mat3 E = pi.dR().transpose() * R_ij;
      const Vec3 r0 = so3::log(E);
      // d r / d bg at the linearization point (Forster eq. 45, rotation row).
      const Mat3 A = -so3::rightJacobianInv(r0) * E.transpose() * pi.J_R_bg();
      H += A.transpose() * A;
      b += A.transpose() * r0;
    }
    const Vec3 delta = -H.ldlt().solve(b);
    bg += delta;
    for (auto& pi : *preints) pi.reintegrate(bg, pi.biasA());
    if (delta.norm() < 1e-7) break;
  }
  return bg;
}

AlignmentResult alignVisualInertial(const std::vector<SE3>& T_b0_bk,
                                    const std::vector<ImuPreintegrator>& preints, double gravity) {
  AlignmentResult res;
  const int n = static_cast<int>(T_b0_bk.size());
  if (n < 3 || static_cast<int>(preints.size()) != n - 1) return res;
  auto build = [&](bool with_g, const Vec3& g_fixed, Eigen::MatrixXd* A, Eigen::VectorXd* y) {
    const int cols = 3 * n + (with_g ? 3 : 0);
    A->setZero(6 * (n - 1), cols);
    y->setZero(6 * (n - 1));
    for (int k = 0; k + 1 < n; ++k) {
      const double dt = preints[k].dt();
      const Mat3 R_i = T_b0_bk[k].rotation();
      const Vec3 dp = T_b0_bk[k + 1].translation() - T_b0_bk[k].translation();
      const int r = 6 * k;
      A->block<3, 3>(r, 3 * k) = Mat3::Identity() * dt;
      y->segment<3>(r) = dp - R_i * preints[k].dp();
      A->block<3, 3>(r + 3, 3 * k) = -Mat3::Identity();
      A->block<3, 3>(r + 3, 3 * (k + 1)) = Mat3::Identity();
      y->segment<3>(r + 3) = R_i * preints[k].dv();
      if (with_g) {
        A->block<3, 3>(r, 3 * n) = Mat3::Identity() * 0.5 * dt * dt;
        A->block<3, 3>(r + 3, 3 * n) = -Mat3::Identity() * dt;
      } else {
        y->segment<3>(r) -= 0.5 * dt * dt * g_fixed;
        y->segment<3>(r + 3) += g_fixed * dt;
      }
    }
  };
  Eigen::MatrixXd A;
  Eigen::VectorXd y;
  build(true, Vec3::Zero(), &A, &y);
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(y);
  const Vec3 g = x.tail<3>();
  res.g_norm_raw = g.norm();
  if (!(std::abs(res.g_norm_raw - gravity) < 0.1 * gravity)) return res;
  res.g_b0 = g.normalized() * gravity;
  build(false, res.g_b0, &A, &y);
  const Eigen::VectorXd v = A.colPivHouseholderQr().solve(y);
  res.v_b0.resize(n);
  for (int k = 0; k < n; ++k) res.v_b0[k] = v.segment<3>(3 * k);
  res.ok = v.allFinite();
  return res;
}

}  // namespace gvio
