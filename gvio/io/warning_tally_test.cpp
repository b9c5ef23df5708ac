#include "gvio/io/warning_tally.hpp"

#include <gtest/gtest.h>

namespace gvio {
namespace {

TEST(WarningTally, CountsByKindKeepsTheFirstExampleAndSortsByKind) {
  WarningTally t;
  EXPECT_TRUE(t.lines().empty());
  t.add("imu0/data.csv: samples with NaN/inf values, skipped", "line 7");
  t.add("cam0/data.csv: rows without a cam1 image, skipped", "line 3");
  t.add("imu0/data.csv: samples with NaN/inf values, skipped", "line 9");
  t.add("GNSSPoses.txt: missing; no ground truth", "");
  t.add("times.txt: rows without both images, skipped", "");
  t.add("times.txt: rows without both images, skipped", "");
  const std::vector<std::string> want = {
      "GNSSPoses.txt: missing; no ground truth",
      "cam0/data.csv: rows without a cam1 image, skipped: 1 (first: line 3)",
      "imu0/data.csv: samples with NaN/inf values, skipped: 2 (first: line 7)",
      "times.txt: rows without both images, skipped: 2"};
  EXPECT_EQ(t.lines(), want);
}

}  // namespace
}  // namespace gvio
