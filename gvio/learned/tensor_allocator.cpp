#include "gvio/learned/tensor_allocator.hpp"

#include <c10/core/CPUAllocator.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <new>
#include <string>
#include <unordered_map>
#include <vector>

namespace gvio::searaft {
namespace {

constexpr size_t kAlign = 64;               // c10's CPU alignment
constexpr size_t kSmallBytes = 64 * 1024;   // below this, glibc's arenas already reuse memory

struct Cache {
  std::mutex m;
  std::unordered_map<size_t, std::vector<void*>> free_blocks;  // rounded size -> blocks
  std::unordered_map<void*, size_t> live;                      // large block -> rounded size
  size_t cached = 0, live_bytes = 0, max_cached = 0, hits = 0, misses = 0;
};

Cache& cache() {
  static Cache* c = new Cache;  // never destroyed: tensors may be freed during exit
  return *c;
}

void* alignedAlloc(size_t n) {
  void* p = nullptr;
  if (posix_memalign(&p, kAlign, n == 0 ? kAlign : n) != 0) return nullptr;
  return p;
}

void freeBlock(void* p) {
  if (!p) return;
  Cache& c = cache();
  {
    std::lock_guard<std::mutex> lock(c.m);
    auto it = c.live.find(p);
    if (it != c.live.end()) {
      const size_t n = it->second;
      c.live.erase(it);
      c.live_bytes -= n;
      if (c.cached + n <= c.max_cached) {
        c.free_blocks[n].push_back(p);
        c.cached += n;
        return;
      }
    }
  }
  std::free(p);
}

class CachingCpuAllocator final : public c10::Allocator {
 public:
  c10::DataPtr allocate(size_t n) const override {
    void* p = nullptr;
    if (n < kSmallBytes) {
      p = alignedAlloc(n);
    } else {
      const size_t r = (n + kAlign - 1) / kAlign * kAlign;
      Cache& c = cache();
      {
        std::lock_guard<std::mutex> lock(c.m);
        auto it = c.free_blocks.find(r);
        if (it != c.free_blocks.end() && !it->second.empty()) {
          p = it->second.back();
          it->second.pop_back();
          c.cached -= r;
          ++c.hits;
        } else {
          ++c.misses;
        }
      }
      if (!p) p = alignedAlloc(r);
      if (p) {
        std::lock_guard<std::mutex> lock(c.m);
        c.live.emplace(p, r);
        c.live_bytes += r;
      }
    }
    if (!p) throw std::bad_alloc();
    return {p, p, &freeBlock, c10::Device(c10::DeviceType::CPU)};
  }
  c10::DeleterFnPtr raw_deleter() const override { return &freeBlock; }
};

std::once_flag g_once;
bool g_installed = false;

}  // namespace

void installTensorAllocator(size_t max_cached_bytes) {
  std::call_once(g_once, [&] {
    const char* e = std::getenv("GVIO_SEARAFT_CACHING_ALLOCATOR");
    if (e && std::string(e) == "0") return;
    cache().max_cached = max_cached_bytes;
    static CachingCpuAllocator alloc;
    // Priority above the default registration, so later defaults do not replace it.
    c10::SetCPUAllocator(&alloc, /*priority=*/1);
    g_installed = true;
  });
}

bool tensorAllocatorInstalled() { return g_installed; }

TensorAllocatorStats tensorAllocatorStats() {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.m);
  return {c.cached, c.live_bytes, c.hits, c.misses};
}

void releaseCachedTensorMemory() {
  Cache& c = cache();
  std::vector<void*> blocks;
  {
    std::lock_guard<std::mutex> lock(c.m);
    for (auto& [n, v] : c.free_blocks) blocks.insert(blocks.end(), v.begin(), v.end());
    c.free_blocks.clear();
    c.cached = 0;
  }
  for (void* p : blocks) std::free(p);
}

}  // namespace gvio::searaft
