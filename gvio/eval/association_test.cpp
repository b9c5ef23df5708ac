#include "gvio/eval/association.hpp"

#include <gtest/gtest.h>

namespace gvio {
namespace {

constexpr TimeNs kMs = 1000000;

TEST(Association, EachEstimateTakesTheNearestGroundTruthWithinTolerance) {
  const std::vector<TimeNs> gt = {0, 10 * kMs, 20 * kMs, 30 * kMs, 40 * kMs, 50 * kMs};
  const std::vector<TimeNs> est = {1 * kMs, 14 * kMs, 36 * kMs, 70 * kMs};
  const auto p = associateByTime(gt, est, 5 * kMs);
  ASSERT_EQ(p.size(), 3u);  // 70 ms has nothing within 5 ms
  EXPECT_EQ(p[0].gt, 0u);
  EXPECT_EQ(p[0].est, 0u);
  EXPECT_EQ(p[1].gt, 1u);
  EXPECT_EQ(p[2].gt, 4u);
  EXPECT_EQ(p[2].est, 2u);
}

TEST(Association, ToleranceIsInclusiveAndTiesGoToTheEarlierStamp) {
  const std::vector<TimeNs> gt = {0, 10 * kMs, 20 * kMs, 30 * kMs};
  const std::vector<TimeNs> est = {5 * kMs, 25 * kMs};
  auto p = associateByTime(gt, est, 5 * kMs);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].gt, 0u);  // 5 ms is equally far from 0 and 10: the earlier wins
  EXPECT_EQ(p[1].gt, 2u);
  EXPECT_TRUE(associateByTime(gt, est, 5 * kMs - 1).empty());
}

TEST(Association, TheShorterTrajectoryDrivesThePairing) {
  // evo pairs from the shorter trajectory: here the ground truth.
  const std::vector<TimeNs> gt = {10 * kMs, 30 * kMs};
  const std::vector<TimeNs> est = {0, 9 * kMs, 12 * kMs, 28 * kMs, 29 * kMs};
  const auto p = associateByTime(gt, est, 5 * kMs);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].est, 1u);
  EXPECT_EQ(p[1].est, 4u);
  // And a pose of the longer one may serve two pairs.
  const auto q = associateByTime({0, 100 * kMs, 200 * kMs}, {99 * kMs, 101 * kMs}, 5 * kMs);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].gt, 1u);
  EXPECT_EQ(q[1].gt, 1u);
}

TEST(Association, UnsortedAndDuplicateStampsBehaveLikeArgmin) {
  const std::vector<TimeNs> gt = {30 * kMs, 10 * kMs, 20 * kMs, 10 * kMs, 0};
  const std::vector<TimeNs> est = {11 * kMs, 19 * kMs};
  const auto p = associateByTime(gt, est, 5 * kMs);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].gt, 1u);  // first of the two 10 ms stamps
  EXPECT_EQ(p[1].gt, 2u);
}

TEST(GreedyAssociation, OneToOneByIncreasingGapWithStrictTolerance) {
  const std::vector<TimeNs> gt = {0, 10 * kMs, 20 * kMs};
  // est 9 ms and 11 ms are both 1 ms from gt 10 ms: the earlier est stamp wins the tie, and
  // 11 ms then has no free gt within 5 ms.
  const std::vector<TimeNs> est = {11 * kMs, 9 * kMs, 25 * kMs};
  const auto p = associateGreedyUnique(gt, est, 5 * kMs);
  ASSERT_EQ(p.size(), 1u);  // 25 is exactly 5 ms from 20: strict '<' drops it
  EXPECT_EQ(p[0].gt, 1u);
  EXPECT_EQ(p[0].est, 1u);
  const auto q = associateGreedyUnique(gt, est, 5 * kMs + 1);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[1].gt, 2u);
  EXPECT_EQ(q[1].est, 2u);
}

}  // namespace
}  // namespace gvio
