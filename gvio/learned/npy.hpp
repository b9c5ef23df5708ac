#pragma once
// NumPy .npy files (format versions 1.0-3.0), the subset gvio exchanges with Python tools:
// little-endian float32 ('<f4') and uint8 ('|u1') arrays in C order.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gvio {

struct NpyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct NpyArray {
  std::string descr;            // "<f4" or "|u1"
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;   // raw data, C order
  int64_t numel() const;
};

NpyArray readNpy(const std::string& path);
// Writes a float32 array of the given shape (C order; data.size() must match).
void writeNpyF32(const std::string& path, const std::vector<int64_t>& shape, const float* data);

}  // namespace gvio
