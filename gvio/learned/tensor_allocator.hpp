#pragma once
// A caching CPU allocator for LibTorch tensors.
//
// LibTorch's CPU allocator hands every large tensor to glibc, which maps it fresh (mmap) and
// unmaps it on free, so each new activation map page-faults on every page. On this VM that
// is 10 us or more per 4 KiB page: most of SEA-RAFT's update block time (233 -> 70 ms at
// 480x752 on 2 threads) and a third of the encoders'. The network allocates the same shapes
// for every pair, so keeping freed blocks by size and handing them out again removes nearly
// all of it. Numbers are unaffected (memory contents are not part of any result).
#include <cstddef>

namespace gvio::searaft {

struct TensorAllocatorStats {
  size_t cached_bytes = 0;   // freed blocks held for reuse
  size_t live_bytes = 0;     // blocks handed out and not yet freed (large ones only)
  size_t hits = 0, misses = 0;
};

// Installs the caching allocator as LibTorch's CPU allocator (once; later calls do nothing).
// Blocks under `kSmallBytes` go straight to malloc; larger ones are cached by exact (64-byte
// rounded) size, up to `max_cached_bytes` in all (the rest is freed). Process-wide: called by
// configureTorchRuntime (torch_runtime.hpp), from the application, never from library code;
// GVIO_SEARAFT_CACHING_ALLOCATOR=0 leaves LibTorch's own allocator in place.
void installTensorAllocator(size_t max_cached_bytes = size_t{2} << 30);
bool tensorAllocatorInstalled();
TensorAllocatorStats tensorAllocatorStats();
// Frees every cached block (e.g. after the last network is gone).
void releaseCachedTensorMemory();

}  // namespace gvio::searaft
