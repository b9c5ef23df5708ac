#pragma once
// A small reader of the safetensors format (https://huggingface.co/docs/safetensors): an
// 8-byte little-endian header length N, N bytes of JSON
//   {"name": {"dtype": "F32", "shape": [..], "data_offsets": [begin, end]}, ...,
//    "__metadata__": {"key": "value", ...}}
// then the raw little-endian tensor bytes, offsets relative to the first byte after the
// header. Every entry is checked (known dtype, shape product x element size == byte count,
// offsets inside the data block, no overlap); any violation is a SafetensorsError naming the
// file and the entry. Torch-free: gvio/learned turns entries into tensors.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace gvio {

struct SafetensorsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class StDtype { kF64, kF32, kF16, kBF16, kI64, kI32, kI16, kI8, kU8, kBool };
// "F32" -> kF32 etc.; throws SafetensorsError on an unknown name.
StDtype parseStDtype(const std::string& s);
const char* stDtypeName(StDtype d);
size_t stDtypeSize(StDtype d);

struct StEntry {
  StDtype dtype = StDtype::kF32;
  std::vector<int64_t> shape;  // [] = scalar
  uint64_t begin = 0, end = 0;  // byte offsets in the data block
  int64_t numel() const;
};

class SafetensorsFile {
 public:
  // Reads and validates the whole file (weights are small: 36-79 MB for SEA-RAFT).
  static SafetensorsFile read(const std::string& path);
  // Parses an in-memory image of a file (tests); `what` names it in errors.
  static SafetensorsFile parse(std::vector<uint8_t> bytes, const std::string& what);

  const std::map<std::string, StEntry>& entries() const { return entries_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  bool has(const std::string& name) const { return entries_.count(name) > 0; }
  const StEntry& entry(const std::string& name) const;  // throws naming the missing key
  const uint8_t* data(const StEntry& e) const { return bytes_.data() + data_start_ + e.begin; }
  // Copies a tensor converted to float32 (F32, F64, F16, BF16 sources).
  std::vector<float> floats(const std::string& name) const;
  const std::string& path() const { return what_; }

 private:
  std::vector<uint8_t> bytes_;
  size_t data_start_ = 0;
  std::string what_;
  std::map<std::string, StEntry> entries_;
  std::map<std::string, std::string> metadata_;
};

// Writes a safetensors file (F32 or I64 tensors from raw bytes); for tests and tools.
struct StWriteTensor {
  std::string name;
  StDtype dtype = StDtype::kF32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;
};
std::vector<uint8_t> writeSafetensors(const std::vector<StWriteTensor>& tensors,
                                      const std::map<std::string, std::string>& metadata = {});

}  // namespace gvio
