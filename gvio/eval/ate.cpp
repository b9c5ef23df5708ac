#include "gvio/eval/ate.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace gvio {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

double angleDeg(const Quat& q) {
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * kRadToDeg;
}

}  // namespace

Alignment parseAlignment(const std::string& s) {
  std::string l = s;
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
  if (l == "none") return Alignment::kNone;
  if (l == "se3") return Alignment::kSe3;
  if (l == "sim3") return Alignment::kSim3;
  throw std::invalid_argument("unknown alignment '" + s + "' (expected se3, sim3 or none)");
}

std::string alignmentName(Alignment a) {
  switch (a) {
    case Alignment::kNone:
      return "none";
    case Alignment::kSe3:
      return "se3";
    case Alignment::kSim3:
      return "sim3";
  }
  return "?";
}

AssociationRule parseAssociationRule(const std::string& s) {
  if (s == "evo") return AssociationRule::kEvo;
  if (s == "tum") return AssociationRule::kTumGreedy;
  throw std::invalid_argument("unknown association rule '" + s + "' (expected evo or tum)");
}

std::string associationRuleName(AssociationRule a) {
  return a == AssociationRule::kEvo ? "evo" : "tum";
}

ErrorStats errorStats(std::vector<double> e) {
  ErrorStats s;
  s.count = e.size();
  if (e.empty()) return s;
  const double n = static_cast<double>(e.size());
  double sum = 0, sq = 0;
  for (double x : e) {
    sum += x;
    sq += x * x;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sq / n);
  double var = 0;
  for (double x : e) var += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(var / n);
  std::sort(e.begin(), e.end());
  s.min = e.front();
  s.max = e.back();
  const size_t m = e.size() / 2;
  s.median = e.size() % 2 ? e[m] : 0.5 * (e[m - 1] + e[m]);  // numpy's median
  return s;
}

AteResult evaluateAte(const std::vector<StampedPose>& gt, const std::vector<StampedPose>& est,
                      const EvalOptions& options) {
  AteResult r;
  r.gt_poses = gt.size();
  r.est_poses = est.size();
  r.max_dt_s = options.max_dt_s;
  r.align = options.align;
  r.association = options.association;
  std::vector<TimeNs> tg(gt.size()), te(est.size());
  for (size_t i = 0; i < gt.size(); ++i) tg[i] = gt[i].t;
  for (size_t i = 0; i < est.size(); ++i) te[i] = est[i].t;
  const TimeNs max_dt = secToNs(options.max_dt_s);
  const std::vector<PosePair> pairs = options.association == AssociationRule::kEvo
                                          ? associateByTime(tg, te, max_dt)
                                          : associateGreedyUnique(tg, te, max_dt);
  r.matched = pairs.size();
  if (pairs.size() < 3) {
    throw std::runtime_error("only " + std::to_string(pairs.size()) + " of " +
                             std::to_string(est.size()) +
                             " estimated poses have a ground-truth pose within max_dt = " +
                             std::to_string(options.max_dt_s) +
                             " s (need at least 3; do the two files share a time base?)");
  }
  Eigen::Matrix3Xd p_est(3, pairs.size()), p_gt(3, pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    p_est.col(k) = est[pairs[k].est].T_w_b.translation();
    p_gt.col(k) = gt[pairs[k].gt].T_w_b.translation();
  }
  if (options.align != Alignment::kNone) {
    try {
      r.T_gt_est = umeyamaAlignment(p_est, p_gt, options.align == Alignment::kSim3);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("alignment failed: ") + e.what());
    }
  }
  std::vector<double> rot_err;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const StampedPose& g = gt[pairs[k].gt];
    const StampedPose a{est[pairs[k].est].t, r.T_gt_est.apply(est[pairs[k].est].T_w_b)};
    r.t.push_back(a.t);
    r.errors_m.push_back((g.T_w_b.translation() - a.T_w_b.translation()).norm());
    rot_err.push_back(angleDeg(g.T_w_b.so3().conjugate() * a.T_w_b.so3()));
    r.gt_matched.push_back(g);
    r.est_aligned.push_back(a);
  }
  r.trans_m = errorStats(r.errors_m);
  r.rot_deg = errorStats(rot_err);
  if (!options.rpe_deltas_m.empty()) {
    r.rpe = evaluateRpe(r.gt_matched, r.est_aligned, options.rpe_deltas_m);
  }
  return r;
}

std::vector<RpeResult> evaluateRpe(const std::vector<StampedPose>& gt,
                                   const std::vector<StampedPose>& est,
                                   const std::vector<double>& deltas_m) {
  if (gt.size() != est.size()) throw std::invalid_argument("evaluateRpe: unmatched inputs");
  // Travelled ground-truth distance at each pose.
  std::vector<double> dist(gt.size(), 0.0);
  for (size_t i = 1; i < gt.size(); ++i) {
    dist[i] = dist[i - 1] + (gt[i].T_w_b.translation() - gt[i - 1].T_w_b.translation()).norm();
  }
  std::vector<RpeResult> out;
  for (double delta : deltas_m) {
    if (!(delta > 0)) throw std::invalid_argument("RPE distance must be > 0");
    std::vector<double> te, re;
    size_t j = 0;
    for (size_t i = 0; i < gt.size(); ++i) {
      j = std::max(j, i + 1);
      while (j < gt.size() && dist[j] - dist[i] < delta) ++j;
      if (j >= gt.size()) break;  // no later pose far enough: later starts cannot have one
      const SE3 dg = gt[i].T_w_b.inverse() * gt[j].T_w_b;
      const SE3 de = est[i].T_w_b.inverse() * est[j].T_w_b;
      const SE3 e = dg.inverse() * de;
      te.push_back(e.translation().norm());
      re.push_back(angleDeg(e.so3()));
    }
    RpeResult r;
    r.delta_m = delta;
    r.trans_m = errorStats(te);
    r.rot_deg = errorStats(re);
    r.trans_mean_pct = r.trans_m.mean / delta * 100.0;
    out.push_back(r);
  }
  return out;
}

}  // namespace gvio
