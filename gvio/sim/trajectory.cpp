#include "gvio/sim/trajectory.hpp"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gvio/sim/rng.hpp"

namespace gvio::sim {
namespace {

// Cumulative cubic B-spline basis (uniform knots), j = 1..3, and its first two derivatives
// with respect to u in [0, 1] (Sommer et al. 2020, eq. 6 with the cubic matrix M~).
struct CumulativeBasis {
  double b[4], db[4], ddb[4];
};

CumulativeBasis cumulativeBasis(double u) {
  CumulativeBasis c;
  const double u2 = u * u, u3 = u2 * u;
  c.b[0] = 1.0;
  c.b[1] = (5.0 + 3.0 * u - 3.0 * u2 + u3) / 6.0;
  c.b[2] = (1.0 + 3.0 * u + 3.0 * u2 - 2.0 * u3) / 6.0;
  c.b[3] = u3 / 6.0;
  c.db[0] = 0.0;
  c.db[1] = (3.0 - 6.0 * u + 3.0 * u2) / 6.0;
  c.db[2] = (3.0 + 6.0 * u - 6.0 * u2) / 6.0;
  c.db[3] = 0.5 * u2;
  c.ddb[0] = 0.0;
  c.ddb[1] = u - 1.0;
  c.ddb[2] = 1.0 - 2.0 * u;
  c.ddb[3] = u;
  return c;
}

}  // namespace

SplineTrajectory::SplineTrajectory(double t_begin_s, double dt_s, std::vector<Vec3> positions,
                                   std::vector<Mat3> rotations, TimeNs origin_ns)
    : t_begin_(t_begin_s),
      dt_(dt_s),
      pos_(std::move(positions)),
      rot_(std::move(rotations)),
      origin_ns_(origin_ns) {
  if (pos_.size() < 4 || pos_.size() != rot_.size() || !(dt_ > 0.0)) {
    throw std::invalid_argument("SplineTrajectory: need >= 4 control poses and dt > 0");
  }
  delta_.assign(rot_.size(), Vec3::Zero());
  for (size_t i = 1; i < rot_.size(); ++i) {
    delta_[i] = so3::log(Mat3(rot_[i - 1].transpose() * rot_[i]));
  }
}

double SplineTrajectory::endSec() const {
  return t_begin_ + static_cast<double>(pos_.size() - 3) * dt_;
}

KinematicState SplineTrajectory::evaluate(double t_s) const {
  const int n_seg = static_cast<int>(pos_.size()) - 3;
  const double s = std::clamp((t_s - t_begin_) / dt_, 0.0, static_cast<double>(n_seg));
  const int i = std::min(static_cast<int>(std::floor(s)), n_seg - 1);
  const double u = s - i;
  const CumulativeBasis c = cumulativeBasis(u);
  const double inv_dt = 1.0 / dt_, inv_dt2 = inv_dt * inv_dt;

  KinematicState st;
  // Position: p = p_i + sum_j B~_j (p_{i+j} - p_{i+j-1}); derivatives term by term.
  Vec3 p = pos_[i];
  for (int j = 1; j <= 3; ++j) {
    const Vec3 dp = pos_[i + j] - pos_[i + j - 1];
    p += c.b[j] * dp;
    st.v_w += c.db[j] * inv_dt * dp;
    st.a_w += c.ddb[j] * inv_dt2 * dp;
  }
  // Orientation: R = R_i prod_j Exp(B~_j d_j). With A_j = Exp(B~_j d_j) and R_j = R_{j-1} A_j:
  //   w_j = A_j^T w_{j-1} + dB~_j d_j
  //   dw_j = A_j^T dw_{j-1} - (dB~_j d_j) x (A_j^T w_{j-1}) + ddB~_j d_j
  // (differentiate R_j^T dR_j/dt; d(A^T)/dt = -hat(dB~ d) A^T since d_j is constant).
  Mat3 R = rot_[i];
  Vec3 w = Vec3::Zero(), dw = Vec3::Zero();
  for (int j = 1; j <= 3; ++j) {
    const Vec3& d = delta_[i + j];
    const Mat3 A = so3::exp(c.b[j] * d);
    const Vec3 rate = c.db[j] * inv_dt * d;
    const Vec3 w_rot = A.transpose() * w;
    dw = A.transpose() * dw - rate.cross(w_rot) + c.ddb[j] * inv_dt2 * d;
    w = w_rot + rate;
    R = R * A;
  }
  st.T_w_b = SE3(R, p);
  st.omega_b = w;
  st.alpha_b = dw;
  return st;
}

MotionPreset parseMotionPreset(const std::string& name) {
  if (name == "slow") return MotionPreset::kSlow;
  if (name == "medium") return MotionPreset::kMedium;
  if (name == "fast") return MotionPreset::kFast;
  throw std::invalid_argument("unknown motion preset '" + name + "' (slow|medium|fast)");
}

std::string toString(MotionPreset preset) {
  switch (preset) {
    case MotionPreset::kSlow:
      return "slow";
    case MotionPreset::kMedium:
      return "medium";
    case MotionPreset::kFast:
      return "fast";
  }
  return "medium";
}

MotionTargets motionTargets(MotionPreset preset) {
  // EuRoC easy / medium / difficult (Burri et al. 2016, table of sequence statistics).
  switch (preset) {
    case MotionPreset::kSlow:
      return {0.4, 0.5};
    case MotionPreset::kMedium:
      return {0.8, 1.0};
    case MotionPreset::kFast:
      return {1.3, 1.6};
  }
  return {0.8, 1.0};
}

TrajectoryStats trajectoryStats(const SplineTrajectory& traj, double t0_s, double t1_s,
                                double step_s) {
  TrajectoryStats s;
  int n = 0;
  Vec3 prev = traj.pose(t0_s).translation();
  for (double t = t0_s; t <= t1_s + 1e-12; t += step_s) {
    const KinematicState k = traj.evaluate(t);
    const double speed = k.v_w.norm();
    s.mean_speed += speed;
    s.max_speed = std::max(s.max_speed, speed);
    s.max_angular_rate = std::max(s.max_angular_rate, k.omega_b.norm());
    s.max_accel = std::max(s.max_accel, k.a_w.norm());
    s.length += (k.T_w_b.translation() - prev).norm();
    prev = k.T_w_b.translation();
    ++n;
  }
  if (n > 0) s.mean_speed /= n;
  return s;
}

Mat3 droneAttitude(double yaw, double pitch, double roll) {
  // Level drone frame d: x forward, y left, z up. EuRoC's body: x up, y right, z forward
  // (the cameras look along body z with image y along -body x), so R_d_b has columns
  // b_x = d_z, b_y = -d_y, b_z = d_x.
  Mat3 R_d_b;
  R_d_b << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  const Mat3 R_w_d =
      (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
       Eigen::AngleAxisd(roll, Vec3::UnitX()))
          .toRotationMatrix();
  return R_w_d * R_d_b;
}

namespace {

// Random walk of control points with persistent direction, kept inside the box.
std::vector<Vec3> randomWaypoints(Rng* rng, const Aabb& box, int n, double step) {
  std::vector<Vec3> pts;
  Vec3 p = box.center() +
           0.25 * box.size().cwiseProduct(Vec3(rng->uniform(-1, 1), rng->uniform(-1, 1), 0.0));
  Vec3 dir(rng->normal(), rng->normal(), 0.0);
  dir.normalize();
  pts.push_back(p);
  for (int k = 1; k < n; ++k) {
    Vec3 next = p;
    for (int attempt = 0; attempt < 50; ++attempt) {
      Vec3 d = dir + 0.7 * Vec3(rng->normal(), rng->normal(), 0.5 * rng->normal());
      d.z() *= 0.4;  // drones mostly move horizontally
      d.normalize();
      next = p + step * rng->uniform(0.6, 1.4) * d;
      if (box.contains(next)) {
        dir = d;
        break;
      }
      // Turn toward the box centre when the walk would leave it.
      dir = (box.center() - p).normalized();
      next = p;
    }
    p = next.cwiseMax(box.lo).cwiseMin(box.hi);
    pts.push_back(p);
  }
  return pts;
}

// Smoothed (AR(1)) random sequence in [-~1, ~1].
std::vector<double> smoothNoise(Rng* rng, int n, double keep) {
  std::vector<double> x(n, 0.0);
  double s = 0.0;
  for (int k = 0; k < n; ++k) {
    s = keep * s + std::sqrt(1.0 - keep * keep) * rng->normal();
    x[k] = s;
  }
  return x;
}

}  // namespace

SplineTrajectory makeTrajectory(MotionPreset preset, uint64_t seed, double duration_s,
                                const Aabb& flight_box, double standstill_s) {
  const MotionTargets target = motionTargets(preset);
  Rng rng = Rng::derive(seed, 0x7261'6a65ULL);
  const double h0 = 1.0;  // nominal knot spacing; rescaled below to hit the mean speed
  const double moving = std::max(duration_s - standstill_s, 0.0) + 2.0;
  const int n_move = static_cast<int>(std::ceil(moving / (0.3 * h0))) + 8;
  const std::vector<Vec3> way = randomWaypoints(&rng, flight_box, n_move, target.mean_speed * h0);
  const std::vector<double> yaw_walk = smoothNoise(&rng, n_move, 0.6);
  const std::vector<double> pitch_n = smoothNoise(&rng, n_move, 0.5);
  const std::vector<double> roll_n = smoothNoise(&rng, n_move, 0.5);
  const double yaw0 = rng.uniform(-M_PI, M_PI);

  // Yaw follows a random walk: increments yaw_amp * noise, so the amplitude sets the peak
  // angular rate. Pitch ~6 deg down on average, +-4 deg; roll +-3 deg.
  auto build = [&](double h, double yaw_amp) {
    std::vector<Vec3> p;
    std::vector<Mat3> R;
    // Standstill: three equal control poses make position, velocity and acceleration of the
    // first moving segment start exactly at rest (C2 junction with the constant part).
    const int n_still = static_cast<int>(std::ceil(standstill_s / h)) + 3;
    double yaw = yaw0;
    const Mat3 R0 = droneAttitude(yaw0, 0.1, 0.0);
    for (int k = 0; k < n_still; ++k) {
      p.push_back(way[0]);
      R.push_back(R0);
    }
    for (int k = 1; k < n_move; ++k) {
      yaw += yaw_amp * yaw_walk[k];
      const double ramp = std::min(1.0, k / 3.0);  // leave rest gently
      p.push_back(way[k]);
      R.push_back(droneAttitude(yaw, 0.1 + ramp * 0.07 * pitch_n[k], ramp * 0.05 * roll_n[k]));
    }
    // Spline starts so that the constant part covers exactly [.., standstill_s].
    const double t_begin = standstill_s - (n_still - 3) * h;
    return SplineTrajectory(t_begin, h, std::move(p), std::move(R));
  };

  double h = h0, yaw_amp = 0.3;
  const double t_eval_end = std::max(duration_s, standstill_s + 1.0);
  for (int iter = 0; iter < 6; ++iter) {
    const SplineTrajectory traj = build(h, yaw_amp);
    const TrajectoryStats st = trajectoryStats(traj, standstill_s, t_eval_end, 0.01);
    // Time scaling by h'/h divides all speeds by that ratio; yaw amplitude scales the rate
    // roughly linearly (the translational part does not rotate the body).
    if (st.mean_speed > 1e-9) h = std::clamp(h * st.mean_speed / target.mean_speed, 0.3, 3.0);
    if (st.max_angular_rate > 1e-9) {
      const double rate_at_new_h = st.max_angular_rate * (traj.knotSpacing() / h);
      yaw_amp = std::clamp(yaw_amp * target.max_angular_rate / rate_at_new_h, 0.02, 1.5);
    }
  }
  return build(h, yaw_amp);
}

SplineTrajectory fitTrajectory(const std::vector<StampedPose>& poses, double duration_s,
                               double knot_spacing_s, double smoothing) {
  if (poses.size() < 4) throw std::invalid_argument("fitTrajectory: need at least 4 poses");
  for (size_t i = 1; i < poses.size(); ++i) {
    if (poses[i].t <= poses[i - 1].t) {
      throw std::invalid_argument("fitTrajectory: timestamps not strictly increasing at pose " +
                                  std::to_string(i));
    }
  }
  const TimeNs t0 = poses.front().t;
  double T = nsToSec(poses.back().t - t0);
  if (duration_s > 0.0) T = std::min(T, duration_s);
  const double h = knot_spacing_s;
  // Control point k is centred at tau_k = (k - 2) h (t_begin = -h), so the spline domain
  // [-h, (n - 4) h] covers [0, T].
  const int n = static_cast<int>(std::ceil(T / h)) + 4;
  const double t_begin = -h;

  std::vector<double> ts;
  std::vector<size_t> idx;
  for (size_t m = 0; m < poses.size(); ++m) {
    const double t = nsToSec(poses[m].t - t0);
    if (t > T + 1e-9) break;
    ts.push_back(t);
    idx.push_back(m);
  }
  // Positions: min sum_m |p(t_m) - p_m|^2 + smoothing * sum_k |p_{k-1} - 2 p_k + p_{k+1}|^2,
  // with p(t) = sum_j B_j(u) p_{i+j} (standard cubic basis from the cumulative one).
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  for (size_t m = 0; m < ts.size(); ++m) {
    const double s = std::clamp((ts[m] - t_begin) / h, 0.0, static_cast<double>(n - 3));
    const int i = std::min(static_cast<int>(std::floor(s)), n - 4);
    const CumulativeBasis c = cumulativeBasis(s - i);
    const double w[4] = {c.b[0] - c.b[1], c.b[1] - c.b[2], c.b[2] - c.b[3], c.b[3]};
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) trip.emplace_back(i + a, i + b, w[a] * w[b]);
      rhs.row(i + a) += w[a] * poses[idx[m]].T_w_b.translation().transpose();
    }
  }
  const double lam = smoothing * static_cast<double>(ts.size()) / n + 1e-9;
  for (int k = 1; k + 1 < n; ++k) {
    const int col[3] = {k - 1, k, k + 1};
    const double w[3] = {1.0, -2.0, 1.0};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) trip.emplace_back(col[a], col[b], lam * w[a] * w[b]);
  }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  if (solver.info() != Eigen::Success) {
    throw std::runtime_error("fitTrajectory: least-squares system is singular");
  }
  const Eigen::MatrixXd P = solver.solve(rhs);

  // Orientations: control rotations = input slerped at the knot centres.
  std::vector<Vec3> pos(n);
  std::vector<Mat3> rot(n);
  size_t m = 0;
  for (int k = 0; k < n; ++k) {
    pos[k] = P.row(k).transpose();
    const double tau = std::clamp((k - 2) * h, 0.0, T);
    while (m + 2 < idx.size() && ts[m + 1] < tau) ++m;
    const size_t m1 = std::min(m + 1, idx.size() - 1);
    const double span = ts[m1] - ts[m];
    const double f = span > 0 ? std::clamp((tau - ts[m]) / span, 0.0, 1.0) : 0.0;
    rot[k] = poses[idx[m]].T_w_b.so3().slerp(f, poses[idx[m1]].T_w_b.so3()).toRotationMatrix();
  }
  return SplineTrajectory(t_begin, h, std::move(pos), std::move(rot), t0);
}

}  // namespace gvio::sim
