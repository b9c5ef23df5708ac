#include "gvio/io/image_io.hpp"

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

cv::Mat readGray8(const std::string& path) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty()) return cv::Mat();
  return toGray8(raw);
}

}  // namespace gvio
