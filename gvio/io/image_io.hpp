#pragma once
// Image loading for dataset readers: any PNG/JPEG the datasets ship, returned as 8-bit gray.
#include <opencv2/core.hpp>
#include <string>

namespace gvio {

// Converts to CV_8UC1: 16-bit data is scaled by the maximum of its type (65535 -> 255, i.e.
// v >> 8, no rounding, so the top code stays 255 and the map is monotone), colour (BGR or
// BGRA, OpenCV's channel order) goes through the ITU-R BT.601 luma weights. Throws
// std::runtime_error for depths other than 8/16-bit unsigned or channel counts other than
// 1, 3, 4.
cv::Mat toGray8(const cv::Mat& image);

// Reads `path` (cv::IMREAD_UNCHANGED, so 16-bit data is not silently truncated by OpenCV)
// and converts it with toGray8. Returns an empty Mat when the file cannot be decoded.
cv::Mat readGray8(const std::string& path);

}  // namespace gvio
