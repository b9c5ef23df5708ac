// The Gaussian map's PLY (`gvio render --map`, report.html).
#include "fuzz/fuzz_common.hpp"
#include "gvio/mapping/gaussian_ply.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = gvio::fuzz::writeInput(data, size, "map.ply");
  try {
    (void)gvio::readGaussianPly(path);
  } catch (const std::exception&) {
  }
  return 0;
}
