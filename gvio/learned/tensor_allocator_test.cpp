#include "gvio/learned/tensor_allocator.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

namespace gvio::searaft {
namespace {

// A freed activation-sized tensor's memory is handed to the next tensor of that size (a cache
// hit, the same address), small tensors bypass the cache, and results are unaffected.
TEST(TensorAllocator, ReusesFreedBlocksOfTheSameSize) {
  installTensorAllocator();
  ASSERT_TRUE(tensorAllocatorInstalled());
  const TensorAllocatorStats s0 = tensorAllocatorStats();
  const void* first = nullptr;
  {
    at::Tensor a = at::full({1, 64, 240, 376}, 2.0f);  // 23 MB
    first = a.data_ptr();
  }
  const TensorAllocatorStats s1 = tensorAllocatorStats();
  EXPECT_GE(s1.cached_bytes, s0.cached_bytes + 64u * 240 * 376 * sizeof(float));
  at::Tensor b = at::full({1, 64, 240, 376}, 3.0f);
  const TensorAllocatorStats s2 = tensorAllocatorStats();
  EXPECT_EQ(b.data_ptr(), first);
  EXPECT_EQ(s2.hits, s1.hits + 1);
  EXPECT_FLOAT_EQ(b.sum().item<float>(), 3.0f * 64 * 240 * 376);
  // Below 64 KiB: not cached.
  { at::Tensor small = at::zeros({100}); }
  EXPECT_EQ(tensorAllocatorStats().cached_bytes, s2.cached_bytes);
  releaseCachedTensorMemory();
  EXPECT_EQ(tensorAllocatorStats().cached_bytes, 0u);
}

}  // namespace
}  // namespace gvio::searaft
