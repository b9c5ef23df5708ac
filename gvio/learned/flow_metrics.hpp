#pragma once
// Flow accuracy and how well an uncertainty ranks the errors (for `gvio flow-eval`).
// Torch-free.
#include <cstddef>
#include <vector>

namespace gvio {

struct FlowErrorStats {
  size_t n = 0;
  double epe = 0;             // mean end-point error (px)
  double median = 0;          // median end-point error (px)
  double out1 = 0, out3 = 0;  // share of errors > 1 px, > 3 px
  bool has_uncertainty = false;
  double spearman = 0;  // rank correlation of uncertainty with error (ties: average ranks)
  // Sparsification: mean error of what is left after removing the share k / bins (k = 0 ..
  // bins - 1) of the samples with the highest uncertainty (curve) or the highest error
  // (oracle). AUSE = the mean of curve - oracle over those points (px); 0 for a perfect ranking.
  std::vector<double> curve, oracle;
  double ause = 0;
};

// `unc` empty: no uncertainty (Spearman and AUSE not computed). Otherwise err.size().
FlowErrorStats errorStats(const std::vector<float>& err, const std::vector<float>& unc, int bins = 20);

// Spearman's rank correlation (Pearson on average ranks); 0 when either side is constant.
double spearman(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace gvio
