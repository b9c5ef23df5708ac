#include "gvio/mapping/map_evaluation.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "gvio/core/time.hpp"

namespace gvio {
namespace {

constexpr double kChi2_3_95 = 7.814727903251178;

// Depth at a sub-pixel position from the four neighbours when they agree within 2% (no
// interpolation across depth edges); false at edges, sky or outside the image.
bool trueDepthAt(const cv::Mat& depth, const Vec2& uv, double* z) {
  const int x0 = static_cast<int>(std::floor(uv.x())), y0 = static_cast<int>(std::floor(uv.y()));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) return false;
  const double ax = uv.x() - x0, ay = uv.y() - y0;
  const float d00 = depth.at<float>(y0, x0), d01 = depth.at<float>(y0, x0 + 1);
  const float d10 = depth.at<float>(y0 + 1, x0), d11 = depth.at<float>(y0 + 1, x0 + 1);
  const float lo = std::min({d00, d01, d10, d11}), hi = std::max({d00, d01, d10, d11});
  if (!(lo > 0.f) || hi > 1.02f * lo) return false;
  *z = (1 - ay) * ((1 - ax) * d00 + ax * d01) + ay * ((1 - ax) * d10 + ax * d11);
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

bool interpolatePose(const std::vector<StampedPose>& traj, TimeNs t, SE3* T_w_b, double max_gap_s) {
  if (traj.empty() || t < traj.front().t || t > traj.back().t) return false;
  auto it = std::lower_bound(traj.begin(), traj.end(), t,
                             [](const StampedPose& p, TimeNs x) { return p.t < x; });
  if (it->t == t) {
    *T_w_b = it->T_w_b;
    return true;
  }
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  if (nsToSec(b.t - a.t) > max_gap_s) return false;
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  const Quat q = a.T_w_b.so3().slerp(s, b.T_w_b.so3());
  const Vec3 p = (1 - s) * a.T_w_b.translation() + s * b.T_w_b.translation();
  *T_w_b = SE3(q, p);
  return true;
}

SurfaceErrorStats surfaceError(const GaussianMap& map, const std::map<int, FrameTruth>& truth,
                               const CameraModel& cam) {
  SurfaceErrorStats st;
  std::vector<double> err, trace;
  for (const MapEntry& e : map.entries()) {
    ++st.total;
    const auto it = truth.find(e.keyframe);
    if (it == truth.end()) continue;
    const Vec3 p_c = it->second.T_w_c0.inverse() * e.mean();
    Vec2 uv;
    double z_true;
    if (p_c.z() <= 0.0 || !cam.project(p_c, &uv) || !trueDepthAt(it->second.depth, uv, &z_true))
      continue;
    err.push_back(std::abs(p_c.z() - z_true) * p_c.norm() / p_c.z());
    trace.push_back(e.covariance().trace());
  }
  st.evaluated = static_cast<int>(err.size());
  if (err.empty()) return st;
  double sum = 0.0, sq = 0.0;
  for (double x : err) {
    sum += x;
    sq += x * x;
  }
  st.mean_m = sum / err.size();
  st.rmse_m = std::sqrt(sq / err.size());
  st.median_m = median(err);
  if (map.mode() == CovarianceMode::kUncertainty) {
    std::vector<size_t> idx(err.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    const size_t half = std::max<size_t>(idx.size() / 2, 1);
    std::nth_element(idx.begin(), idx.begin() + (half - 1), idx.end(),
                     [&](size_t a, size_t b) { return trace[a] < trace[b]; });
    std::vector<double> sel;
    for (size_t i = 0; i < half; ++i) sel.push_back(err[idx[i]]);
    double s = 0.0;
    for (double x : sel) s += x;
    st.mean_certain_half_m = s / sel.size();
    st.median_certain_half_m = median(sel);
  }
  return st;
}

void appendCoverageTerms(const KeyframePoints& kf, const cv::Mat& depth, const CameraModel& cam,
                         std::vector<double>* d2, std::vector<double>* e2) {
  for (size_t i = 0; i < kf.points.size(); ++i) {
    double z_true;
    Vec3 ray;
    if (!trueDepthAt(depth, kf.uv_l[i], &z_true) || !cam.unproject(kf.uv_l[i], &ray) ||
        ray.z() <= 0.0)
      continue;
    const Vec3 e = kf.points[i].p_c0 - ray * (z_true / ray.z());
    if (d2) d2->push_back(e.dot(kf.points[i].H_c0 * e));
    if (e2) e2->push_back(e.squaredNorm());
  }
}

CoverageStats coverageFromSquaredDistances(const std::vector<double>& d2) {
  CoverageStats st;
  st.evaluated = static_cast<int>(d2.size());
  if (d2.empty()) return st;
  st.inside_95 = static_cast<double>(std::count_if(d2.begin(), d2.end(),
                                                   [](double x) { return x <= kChi2_3_95; })) /
                 d2.size();
  st.median_d2 = median(d2);
  st.scale_for_95 = quantile(d2, 0.95) / kChi2_3_95;
  return st;
}

CoverageStats ellipsoidCoverage(const std::vector<KeyframePoints>& keyframes,
                                const std::map<int, FrameTruth>& truth, const CameraModel& cam,
                                double iso_sigma_m) {
  std::vector<double> d2, e2;
  for (const KeyframePoints& kf : keyframes) {
    const auto it = truth.find(kf.frame_index);
    if (it != truth.end()) appendCoverageTerms(kf, it->second.depth, cam, &d2, &e2);
  }
  if (iso_sigma_m > 0.0)
    for (double& x : e2) x /= iso_sigma_m * iso_sigma_m;
  return coverageFromSquaredDistances(iso_sigma_m > 0.0 ? e2 : d2);
}

}  // namespace gvio
