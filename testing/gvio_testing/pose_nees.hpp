#pragma once
// Test helpers (gvio::testing target): the NEES of a run's poses against the truth with their
// covariances (RunResult::trajectory_cov); judged by the chi-square band of chi2.hpp.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/pipeline/runner.hpp"
#include "gvio_testing/chi2.hpp"

namespace gvio::test_support {

// The NEES of the run's poses against the truth with their trajectory_cov covariances: the
// truth anchored onto the first pose by the yaw and translation the estimator cannot observe
// (its prior fixes them there), errors e = (p_true - p_est, Log(R_true R_est^T)) in the world
// frame, every `every`-th pose (consecutive errors are strongly correlated). Averages of the
// full 6-dof NEES and of its position (3-dof) and rotation (3-dof) parts.
struct Nees {
  double full = 0, position = 0, rotation = 0;
  size_t samples = 0;
};
inline Nees neesOf(const std::string& dataset, const RunResult& r, size_t every) {
  EurocReader reader(dataset);
  const std::vector<StampedPose> gt = readTrajectory(*reader.groundTruthPath());
  const auto truthAt = [&](TimeNs t) {
    auto it = std::lower_bound(gt.begin(), gt.end(), t,
                               [](const StampedPose& p, TimeNs x) { return p.t < x; });
    if (it == gt.end() || (it != gt.begin() && t - (it - 1)->t < it->t - t)) --it;
    return it->T_w_b;
  };
  const SE3 first_true = truthAt(r.trajectory[0].t);
  const Mat3 R = r.trajectory[0].T_w_b.rotation() * first_true.rotation().transpose();
  const Mat3 R_yaw =
      Eigen::AngleAxisd(std::atan2(R(1, 0), R(0, 0)), Vec3::UnitZ()).toRotationMatrix();
  const SE3 anchor(R_yaw, r.trajectory[0].T_w_b.translation() - R_yaw * first_true.translation());
  Nees n;
  for (size_t i = every; i < r.trajectory.size(); i += every) {
    const SE3 truth = anchor * truthAt(r.trajectory[i].t);
    const SE3& est = r.trajectory[i].T_w_b;
    Vec6 e;
    e.head<3>() = truth.translation() - est.translation();
    e.tail<3>() = so3::log(Quat(Mat3(truth.rotation() * est.rotation().transpose())));
    const Mat6& C = r.trajectory_cov[i];
    if (!C.allFinite()) continue;
    n.full += e.dot(C.ldlt().solve(e));
    n.position += e.head<3>().dot(C.topLeftCorner<3, 3>().ldlt().solve(e.head<3>()));
    n.rotation += e.tail<3>().dot(C.bottomRightCorner<3, 3>().ldlt().solve(e.tail<3>()));
    ++n.samples;
  }
  n.full /= n.samples;
  n.position /= n.samples;
  n.rotation /= n.samples;
  return n;
}

}  // namespace gvio::test_support
