#include "gvio/core/memory.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace {

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && __GLIBC_PREREQ(2, 33)
// A 20 MB block is served from the heap (not a fresh mapping) once the policy is set, and a
// freed block is reused rather than returned: the mapped-block count does not move and the
// second allocation is the same memory.
TEST(Memory, LargeBlocksComeFromTheHeapAndAreReused) {
  ASSERT_TRUE(gvio::keepFreedMemoryForReuse());
  EXPECT_TRUE(gvio::keepFreedMemoryForReuse());  // idempotent
  const size_t n = 20u << 20;
  const size_t mapped_before = mallinfo2().hblks;
  char* a = static_cast<char*>(std::malloc(n));
  ASSERT_NE(a, nullptr);
  std::memset(a, 1, n);
  EXPECT_EQ(mallinfo2().hblks, mapped_before) << "a 20 MB block was mmapped";
  std::free(a);
  char* b = static_cast<char*>(std::malloc(n));
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b, a) << "the freed block was not reused";
  std::free(b);
}
#endif

}  // namespace
