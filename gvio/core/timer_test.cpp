#include "gvio/core/timer.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace gvio {
namespace {

TEST(Timer, StatisticsAreExact) {
  TimerRegistry reg;
  for (double ms : {1.0, 2.0, 3.0, 4.0}) reg.add("x", ms);
  const TimerStats s = reg.get("x");
  EXPECT_EQ(s.count, 4);
  EXPECT_DOUBLE_EQ(s.mean_ms, 2.5);
  EXPECT_NEAR(s.stdMs(), std::sqrt(5.0 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.max_ms, 4.0);
  EXPECT_DOUBLE_EQ(s.total_ms, 10.0);
}

TEST(Timer, MergeEqualsPooledStatistics) {
  TimerRegistry a, b, all;
  for (double ms : {1.0, 5.0, 2.0}) a.add("t", ms), all.add("t", ms);
  for (double ms : {7.0, 3.0}) b.add("t", ms), all.add("t", ms);
  a.merge(b);
  EXPECT_EQ(a.get("t").count, 5);
  EXPECT_NEAR(a.get("t").mean_ms, all.get("t").mean_ms, 1e-12);
  EXPECT_NEAR(a.get("t").stdMs(), all.get("t").stdMs(), 1e-12);
  EXPECT_DOUBLE_EQ(a.get("t").max_ms, 7.0);
}

TEST(Timer, ScopedTimerRecordsOnce) {
  TimerRegistry reg;
  {
    ScopedTimer t(&reg, "scope");
    EXPECT_GE(t.stop(), 0.0);
    EXPECT_EQ(t.stop(), 0.0);
  }
  EXPECT_EQ(reg.get("scope").count, 1);
  EXPECT_NE(reg.table().find("scope"), std::string::npos);
}

}  // namespace
}  // namespace gvio

namespace gvio {
namespace {
TEST(Timer, CopyIsASnapshot) {
  TimerRegistry a;
  a.add("x", 2.0);
  TimerRegistry b = a;
  a.add("x", 4.0);
  EXPECT_EQ(b.get("x").count, 1);
  b = a;
  EXPECT_EQ(b.get("x").count, 2);
}
}  // namespace
}  // namespace gvio
