#pragma once
// LibTorch's process-wide settings: the caching CPU allocator (tensor_allocator.hpp) and the
// number of intra-op threads. They belong to the process, not to one network, so library code
// never changes them: the application (apps/: `gvio run` when it first builds a SEA-RAFT
// matcher, `gvio flow`, `gvio train`, `gvio flow-eval`), a benchmark or a test's global
// environment calls this once. Calling it again only changes the thread count.

namespace gvio::searaft {

// threads > 0: that many intra-op threads; 0: every core (Debian's LibTorch starts with 1).
// The allocator is installed unless GVIO_SEARAFT_CACHING_ALLOCATOR=0.
void configureTorchRuntime(int threads);

}  // namespace gvio::searaft
