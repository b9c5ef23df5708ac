// Trajectories: TUM (`t x y z qx qy qz qw`) and EuRoC ground truth CSV, the format detected
// as `gvio eval --gt/--est` does.
#include "fuzz/fuzz_common.hpp"
#include "gvio/io/trajectory_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = gvio::fuzz::writeInput(data, size, "trajectory.txt");
  try {
    (void)gvio::readTrajectory(path);
  } catch (const std::exception&) {
  }
  try {
    (void)gvio::readEurocGroundTruth(path);
  } catch (const std::exception&) {
  }
  return 0;
}
