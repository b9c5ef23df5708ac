#include "gvio/core/memory.hpp"

#include <cstdlib>  // defines __GLIBC__ on glibc
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gvio {

bool keepFreedMemoryForReuse() {
#if defined(__SANITIZE_ADDRESS__)
  return false;
#elif defined(__GLIBC__)
  static const bool ok = [] {
    // 32 MiB is glibc's upper limit for M_MMAP_THRESHOLD on 64-bit; setting it also turns
    // off the adaptive threshold. Trimming only beyond 1 GiB free at the heap top.
    const bool a = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;
    const bool b = mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024) == 1;
    return a && b;
  }();
  return ok;
#else
  return false;
#endif
}

}  // namespace gvio
