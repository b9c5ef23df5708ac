#include "gvio/learned/flow_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace gvio {
namespace {

TEST(FlowMetrics, RatesAndMeans) {
  const FlowErrorStats s = errorStats({0.5f, 2.0f, 4.0f}, {});
  EXPECT_EQ(s.n, 3u);
  EXPECT_NEAR(s.epe, 6.5 / 3, 1e-9);
  EXPECT_NEAR(s.median, 2.0, 1e-9);
  EXPECT_NEAR(s.out1, 2.0 / 3, 1e-9);
  EXPECT_NEAR(s.out3, 1.0 / 3, 1e-9);
  EXPECT_FALSE(s.has_uncertainty);
}

TEST(FlowMetrics, SpearmanWithTiesUsesAverageRanks) {
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {10, 20, 30, 45}), 1.0, 1e-12);
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0, 1e-12);
  // ranks (0.5, 0.5, 2) vs (0, 1, 2): 1.5 / sqrt(1.5 * 2)
  EXPECT_NEAR(spearman({1, 1, 2}, {1, 2, 3}), 1.5 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(spearman({1, 1, 1}, {1, 2, 3}), 0.0);
}

TEST(FlowMetrics, SparsificationAgainstTheOracle) {
  const std::vector<float> err{1, 2, 3, 4};
  const FlowErrorStats good = errorStats(err, {0.1f, 0.2f, 0.3f, 0.4f}, 2);
  EXPECT_NEAR(good.ause, 0.0, 1e-12);
  EXPECT_NEAR(good.spearman, 1.0, 1e-12);
  // Reversed: removing half drops errors 1, 2 (mean left 3.5) while the oracle leaves 1.5.
  const FlowErrorStats bad = errorStats(err, {0.4f, 0.3f, 0.2f, 0.1f}, 2);
  ASSERT_EQ(bad.curve.size(), 2u);
  EXPECT_NEAR(bad.curve[0], 2.5, 1e-12);
  EXPECT_NEAR(bad.curve[1], 3.5, 1e-12);
  EXPECT_NEAR(bad.oracle[1], 1.5, 1e-12);
  EXPECT_NEAR(bad.ause, 1.0, 1e-12);
  EXPECT_THROW(errorStats(err, {0.1f}), std::invalid_argument);
}

}  // namespace
}  // namespace gvio
