#include "gvio/io/image_io.hpp"

#include <algorithm>
#include <fstream>
#include <initializer_list>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace gvio {

namespace {

// v >> 8 per element: 16-bit full scale (65535) maps onto 8-bit full scale (255).
// convertTo(CV_8U, 1/256.) would round (e.g. 65535 -> 256 -> saturated, 384 -> 2).
cv::Mat shift16To8(const cv::Mat& image16) {
  cv::Mat out(image16.size(), CV_MAKETYPE(CV_8U, image16.channels()));
  const int n = image16.cols * image16.channels();
  for (int r = 0; r < image16.rows; ++r) {
    const uint16_t* src = image16.ptr<uint16_t>(r);
    uint8_t* dst = out.ptr<uint8_t>(r);
    for (int c = 0; c < n; ++c) dst[c] = static_cast<uint8_t>(src[c] >> 8);
  }
  return out;
}

}  // namespace

cv::Mat toGray8(const cv::Mat& image) {
  if (image.empty()) return cv::Mat();
  cv::Mat img8;
  if (image.depth() == CV_8U) {
    img8 = image;
  } else if (image.depth() == CV_16U) {
    img8 = shift16To8(image);
  } else {
    throw std::runtime_error("unsupported image depth (only 8- and 16-bit unsigned are read)");
  }
  cv::Mat gray;
  switch (img8.channels()) {
    case 1:
      gray = img8;
      break;
    case 3:
      cv::cvtColor(img8, gray, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(img8, gray, cv::COLOR_BGRA2GRAY);
      break;
    default:
      throw std::runtime_error("unsupported channel count " + std::to_string(img8.channels()));
  }
  // Never hand out a view of the caller's buffer.
  return gray.data == image.data ? gray.clone() : gray;
}

bool imageFormatSupported(const unsigned char* h, size_t n) {
  auto starts = [&](std::initializer_list<unsigned char> m) {
    return n >= m.size() && std::equal(m.begin(), m.end(), h);
  };
  return starts({0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a}) ||  // PNG
         starts({0xff, 0xd8, 0xff}) ||                               // JPEG
         starts({'I', 'I', 0x2a, 0x00}) || starts({'M', 'M', 0x00, 0x2a}) ||  // TIFF
         starts({'B', 'M'}) ||                                       // BMP
         (n >= 2 && h[0] == 'P' && h[1] >= '2' && h[1] <= '6');     // PGM/PPM (P2-P6)
}

const char* supportedImageFormats() { return "PNG, JPEG, TIFF, BMP or PGM/PPM"; }

bool imageFileSupported(const std::string& path) {
  unsigned char head[8] = {0};
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  return imageFormatSupported(head, static_cast<size_t>(in.gcount()));
}

cv::Mat readGray8(const std::string& path) {
  if (!imageFileSupported(path)) return cv::Mat();
  // (A truncated JPEG whose markers ask to skip tens of kB costs libjpeg's file source ~70 ms
  // of re-reading the file's end; decoding from memory would avoid it but makes every PNG
  // 1.5-2x slower to decode, so the file path stays. Found by fuzz_image, session 10.)
  const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty()) return cv::Mat();
  return toGray8(raw);
}

}  // namespace gvio
