#include "gvio/learned/flow_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace gvio {

namespace {

std::vector<double> averageRanks(const std::vector<float>& v) {
  std::vector<size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < idx.size();) {
    size_t j = i;
    while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
    const double avg = 0.5 * static_cast<double>(i + j);
    for (size_t k = i; k <= j; ++k) r[idx[k]] = avg;
    i = j + 1;
  }
  return r;
}

// Mean of err over the samples left after dropping the first k of `order`, for k = n*b/bins.
std::vector<double> sparsify(const std::vector<float>& err, const std::vector<size_t>& order,
                             int bins) {
  const size_t n = err.size();
  // Suffix sums of err along the order: mean of order[k..n).
  std::vector<double> suffix(n + 1, 0.0);
  for (size_t i = n; i-- > 0;) suffix[i] = suffix[i + 1] + err[order[i]];
  std::vector<double> out;
  for (int b = 0; b < bins; ++b) {
    const size_t k = n * static_cast<size_t>(b) / static_cast<size_t>(bins);
    out.push_back(suffix[k] / static_cast<double>(n - k));
  }
  return out;
}

}  // namespace

double spearman(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("spearman: sizes differ");
  const size_t n = a.size();
  if (n < 2) return 0.0;
  const std::vector<double> ra = averageRanks(a), rb = averageRanks(b);
  const double m = 0.5 * static_cast<double>(n - 1);  // mean rank
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) {
    sab += (ra[i] - m) * (rb[i] - m);
    saa += (ra[i] - m) * (ra[i] - m);
    sbb += (rb[i] - m) * (rb[i] - m);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

FlowErrorStats errorStats(const std::vector<float>& err, const std::vector<float>& unc, int bins) {
  FlowErrorStats s;
  s.n = err.size();
  if (s.n == 0) return s;
  double sum = 0;
  size_t o1 = 0, o3 = 0;
  for (float e : err) {
    sum += e;
    o1 += e > 1.0f;
    o3 += e > 3.0f;
  }
  const double n = static_cast<double>(s.n);
  s.epe = sum / n;
  s.out1 = static_cast<double>(o1) / n;
  s.out3 = static_cast<double>(o3) / n;
  std::vector<float> sorted = err;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(s.n / 2), sorted.end());
  s.median = sorted[s.n / 2];
  if (unc.empty()) return s;
  if (unc.size() != err.size()) throw std::invalid_argument("errorStats: uncertainty size differs");
  s.has_uncertainty = true;
  s.spearman = spearman(unc, err);
  std::vector<size_t> by_unc(s.n), by_err(s.n);
  std::iota(by_unc.begin(), by_unc.end(), 0);
  std::iota(by_err.begin(), by_err.end(), 0);
  std::stable_sort(by_unc.begin(), by_unc.end(),
                   [&](size_t a, size_t b) { return unc[a] > unc[b]; });
  std::stable_sort(by_err.begin(), by_err.end(),
                   [&](size_t a, size_t b) { return err[a] > err[b]; });
  s.curve = sparsify(err, by_unc, bins);
  s.oracle = sparsify(err, by_err, bins);
  double area = 0;
  for (int b = 0; b < bins; ++b)
    area += s.curve[static_cast<size_t>(b)] - s.oracle[static_cast<size_t>(b)];
  s.ause = area / bins;
  return s;
}

}  // namespace gvio
