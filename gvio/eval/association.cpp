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

}  // namespace gvio
