#pragma once
// Test helper (gvio::testing target): chi-square quantiles for the NEES consistency bands.
#include <cmath>

namespace gvio::test_support {

// The chi-square quantile (Wilson-Hilferty) at the standard normal quantile z, for NEES bands.
inline double chi2Quantile(double n, double z) {
  const double a = 2.0 / (9.0 * n);
  return n * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
}

}  // namespace gvio::test_support
