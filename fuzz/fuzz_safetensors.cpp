// safetensors (SEA-RAFT weights): header, entries, and every tensor converted to float.
#include "fuzz/fuzz_common.hpp"
#include "gvio/learned/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const gvio::SafetensorsFile f =
        gvio::SafetensorsFile::parse(std::vector<uint8_t>(data, data + size), "fuzz.safetensors");
    for (const auto& [name, e] : f.entries()) (void)f.floats(name);
  } catch (const std::exception&) {
  }
  return 0;
}
