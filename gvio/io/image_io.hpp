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

// The image formats gvio decodes, by their leading bytes: PNG, JPEG, TIFF, BMP and binary or
// ASCII PGM/PPM. OpenCV's imread/imdecode would also hand any other bytes to every decoder it
// was built with (Debian's: GDAL, GDCM for DICOM, OpenJPEG, ...), some of which abort the
// process on malformed input (found by fuzz_image: a file with "DICM" at byte 128 makes GDCM
// fail an assert()); gvio never offers them anything else.
bool imageFormatSupported(const unsigned char* head, size_t size);
const char* supportedImageFormats();  // "PNG, JPEG, TIFF, BMP or PGM/PPM"
// imageFormatSupported on the file's first bytes (false when it cannot be read). Every
// cv::imread in gvio is behind it.
bool imageFileSupported(const std::string& path);

// Reads `path` (cv::IMREAD_UNCHANGED, so 16-bit data is not silently truncated by OpenCV)
// and converts it with toGray8. Returns an empty Mat when the file cannot be decoded or is not
// in one of the supported formats.
cv::Mat readGray8(const std::string& path);

}  // namespace gvio
