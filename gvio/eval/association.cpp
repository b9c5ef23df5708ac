#include "gvio/eval/association.hpp"

#include <algorithm>
#include <numeric>

namespace gvio {

namespace {

// For each query stamp, the index of the nearest reference stamp (first occurrence on ties,
// earlier stamp on equal distance), or npos when none lies within max_dt.
std::vector<size_t> nearest(const std::vector<TimeNs>& query, const std::vector<TimeNs>& ref,
                            TimeNs max_dt) {
  const size_t npos = static_cast<size_t>(-1);
  std::vector<size_t> order(ref.size());
  std::iota(order.begin(), order.end(), 0);
  // Stable: among equal stamps the first occurrence stays first, as argmin would pick it.
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ref[a] < ref[b]; });
  std::vector<TimeNs> sorted(ref.size());
  for (size_t i = 0; i < order.size(); ++i) sorted[i] = ref[order[i]];
  std::vector<size_t> out(query.size(), npos);
  for (size_t q = 0; q < query.size(); ++q) {
    const TimeNs t = query[q];
    const auto hi = std::lower_bound(sorted.begin(), sorted.end(), t);  // first stamp >= t
    size_t cand[2] = {npos, npos};
    TimeNs dt[2] = {0, 0};
    if (hi != sorted.begin()) {  // the largest stamp < t, first of its duplicates
      const auto lo = std::lower_bound(sorted.begin(), hi, *(hi - 1));
      cand[0] = order[static_cast<size_t>(lo - sorted.begin())];
      dt[0] = t - *lo;
    }
    if (hi != sorted.end()) {
      cand[1] = order[static_cast<size_t>(hi - sorted.begin())];
      dt[1] = *hi - t;
    }
    size_t best = cand[0];
    TimeNs best_dt = dt[0];
    // Equal distance: numpy's argmin keeps the lower index of the caller's array.
    if (cand[1] != npos &&
        (best == npos || dt[1] < best_dt || (dt[1] == best_dt && cand[1] < best))) {
      best = cand[1];
      best_dt = dt[1];
    }
    if (best != npos && best_dt <= max_dt) out[q] = best;
  }
  return out;
}

}  // namespace

std::vector<PosePair> associateByTime(const std::vector<TimeNs>& gt, const std::vector<TimeNs>& est,
                                      TimeNs max_dt) {
  std::vector<PosePair> pairs;
  const size_t npos = static_cast<size_t>(-1);
  if (gt.size() < est.size()) {
    const std::vector<size_t> m = nearest(gt, est, max_dt);
    for (size_t i = 0; i < m.size(); ++i) {
      if (m[i] != npos) pairs.push_back({i, m[i]});
    }
  } else {
    const std::vector<size_t> m = nearest(est, gt, max_dt);
    for (size_t i = 0; i < m.size(); ++i) {
      if (m[i] != npos) pairs.push_back({m[i], i});
    }
  }
  return pairs;
}

std::vector<PosePair> associateGreedyUnique(const std::vector<TimeNs>& gt,
                                            const std::vector<TimeNs>& est, TimeNs max_dt) {
  struct Candidate {
    TimeNs dt, t_gt, t_est;
    size_t gt, est;
  };
  std::vector<size_t> order(est.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return est[a] < est[b]; });
  std::vector<TimeNs> sorted(est.size());
  for (size_t i = 0; i < order.size(); ++i) sorted[i] = est[order[i]];
  std::vector<Candidate> cand;
  for (size_t g = 0; g < gt.size(); ++g) {
    // Every estimate stamp strictly inside (t - max_dt, t + max_dt).
    auto it = std::upper_bound(sorted.begin(), sorted.end(), gt[g] - max_dt);
    for (; it != sorted.end() && *it < gt[g] + max_dt; ++it) {
      const size_t k = static_cast<size_t>(it - sorted.begin());
      cand.push_back({std::llabs(*it - gt[g]), gt[g], *it, g, order[k]});
    }
  }
  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    if (a.dt != b.dt) return a.dt < b.dt;
    if (a.t_gt != b.t_gt) return a.t_gt < b.t_gt;
    return a.t_est < b.t_est;
  });
  std::vector<PosePair> pairs;
  std::vector<bool> gt_used(gt.size(), false), est_used(est.size(), false);
  for (const Candidate& c : cand) {
    if (gt_used[c.gt] || est_used[c.est]) continue;
    gt_used[c.gt] = true;
    est_used[c.est] = true;
    pairs.push_back({c.gt, c.est});
  }
  std::sort(pairs.begin(), pairs.end(),
            [&](const PosePair& a, const PosePair& b) { return gt[a.gt] < gt[b.gt]; });
  return pairs;
}

}  // namespace gvio
