// The learned tests run as the application does: LibTorch configured once for the process
// (every core, caching allocator), by this global environment.
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

#include "gvio/learned/tensor_allocator.hpp"
#include "gvio/learned/torch_runtime.hpp"

namespace {

class TorchRuntime : public ::testing::Environment {
 public:
  void SetUp() override { gvio::searaft::configureTorchRuntime(0); }
};
const auto* const kTorchRuntime = ::testing::AddGlobalTestEnvironment(new TorchRuntime);

TEST(TorchRuntime, SetsThreadsAndInstallsTheAllocator) {
  const int all = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  EXPECT_EQ(at::get_num_threads(), all);
  EXPECT_TRUE(gvio::searaft::tensorAllocatorInstalled());
  gvio::searaft::configureTorchRuntime(1);
  EXPECT_EQ(at::get_num_threads(), 1);
  gvio::searaft::configureTorchRuntime(0);
  EXPECT_EQ(at::get_num_threads(), all);
}

}  // namespace
