#include "gvio/learned/torch_runtime.hpp"

#include "gvio/learned/searaft_flow.hpp"
#include "gvio/learned/tensor_allocator.hpp"

namespace gvio::searaft {

void configureTorchRuntime(int threads) {
  // Reuse activation memory across passes instead of page-faulting fresh maps each time.
  installTensorAllocator();
  setThreads(threads);
}

}  // namespace gvio::searaft
