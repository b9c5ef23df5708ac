// Image files (PNG, JPEG, anything OpenCV decodes) through the readers' loader.
#include "fuzz/fuzz_common.hpp"
#include "gvio/io/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = gvio::fuzz::writeInput(data, size, "image.png");
  try {
    (void)gvio::readGray8(path);
  } catch (const std::exception&) {
  }
  return 0;
}
