#include "gvio/core/time.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace gvio {
namespace {

TEST(Time, ParsesNineDecimalsExactly) {
  TimeNs t = 0;
  ASSERT_TRUE(parseTimeSec("1403715273.262142976", &t));
  EXPECT_EQ(t, 1403715273262142976LL);
  ASSERT_TRUE(parseTimeSec("  1311868164.3633 ", &t));
  EXPECT_EQ(t, 1311868164363300000LL);
  ASSERT_TRUE(parseTimeSec("12", &t));
  EXPECT_EQ(t, 12 * kNsPerSec);
  ASSERT_TRUE(parseTimeSec("-0.5", &t));
  EXPECT_EQ(t, -500000000LL);
  ASSERT_TRUE(parseTimeSec("0.1234567896", &t));  // 10th digit rounds
  EXPECT_EQ(t, 123456790LL);
  ASSERT_TRUE(parseTimeSec("1.5e3", &t));
  EXPECT_EQ(t, 1500 * kNsPerSec);
}

TEST(Time, RejectsMalformed) {
  TimeNs t = 0;
  EXPECT_FALSE(parseTimeSec("", &t));
  EXPECT_FALSE(parseTimeSec("abc", &t));
  EXPECT_FALSE(parseTimeSec("1.2.3", &t));
  EXPECT_FALSE(parseTimeSec("12x", &t));
  EXPECT_FALSE(parseTimeSec("99999999999999", &t));  // overflows int64 ns
}

TEST(Time, TheInt64RangeEndsExactlyAtItsLimit) {
  // Found by fuzz_trajectory (fuzz/regressions/trajectory): 17311868167 s passed the old
  // guard and overflowed whole * 1e9 (undefined behaviour, a wrapped stamp).
  TimeNs t = 0;
  EXPECT_FALSE(parseTimeSec("17311868167", &t));
  EXPECT_FALSE(parseTimeSec("9223372037", &t));
  ASSERT_TRUE(parseTimeSec("9223372036.854775807", &t));
  EXPECT_EQ(t, std::numeric_limits<int64_t>::max());
  EXPECT_FALSE(parseTimeSec("9223372036.854775808", &t));
  ASSERT_TRUE(parseTimeSec("-9223372036.854775807", &t));
  EXPECT_EQ(t, -std::numeric_limits<int64_t>::max());
  EXPECT_FALSE(parseTimeSec("1e300", &t));   // the exponent branch: no llround overflow
  EXPECT_FALSE(parseTimeSec("-2e10", &t));
}

TEST(Time, FormatRoundTrips) {
  for (TimeNs t : {0LL, 1LL, 999999999LL, 1403715273262142976LL, -1500000000LL}) {
    TimeNs back = 0;
    ASSERT_TRUE(parseTimeSec(formatTimeSec(t), &back));
    EXPECT_EQ(back, t);
  }
  EXPECT_EQ(formatTimeSec(1403715273262142976LL), "1403715273.262142976");
  EXPECT_NEAR(nsToSec(1500000000LL), 1.5, 1e-15);
  EXPECT_EQ(secToNs(1.5), 1500000000LL);
}

}  // namespace
}  // namespace gvio
