// .npy arrays (the SEA-RAFT parity fixture's format).
#include "fuzz/fuzz_common.hpp"
#include "gvio/learned/npy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = gvio::fuzz::writeInput(data, size, "array.npy");
  try {
    (void)gvio::readNpy(path);
  } catch (const std::exception&) {
  }
  return 0;
}
