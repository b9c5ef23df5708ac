#include "gvio/io/image_io.hpp"

#include <gtest/gtest.h>

#include <initializer_list>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace gvio {
namespace {

TEST(ImageIo, SixteenBitScalesByTheTypesMaximum) {
  cv::Mat img16(1, 6, CV_16UC1);
  const uint16_t in[6] = {0, 255, 256, 384, 65280, 65535};
  const uint8_t expect[6] = {0, 0, 1, 1, 255, 255};
  for (int i = 0; i < 6; ++i) img16.at<uint16_t>(0, i) = in[i];
  const cv::Mat g = toGray8(img16);
  ASSERT_EQ(g.type(), CV_8UC1);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(g.at<uint8_t>(0, i), expect[i]) << i;
}

TEST(ImageIo, ColourGoesToLuma) {
  cv::Mat bgr(2, 2, CV_8UC3, cv::Scalar(10, 200, 40));  // B G R
  const cv::Mat g = toGray8(bgr);
  ASSERT_EQ(g.type(), CV_8UC1);
  // BT.601: 0.299 R + 0.587 G + 0.114 B
  EXPECT_NEAR(g.at<uint8_t>(1, 1), 0.299 * 40 + 0.587 * 200 + 0.114 * 10, 1.0);
  cv::Mat bgra(2, 2, CV_16UC4, cv::Scalar(10 << 8, 200 << 8, 40 << 8, 65535));
  EXPECT_EQ(cv::norm(toGray8(bgra), g, cv::NORM_INF), 0.0);
}

TEST(ImageIo, EightBitGrayIsCopiedNotAliased) {
  cv::Mat img(3, 3, CV_8UC1, cv::Scalar(5));
  cv::Mat g = toGray8(img);
  g.setTo(9);
  EXPECT_EQ(img.at<uint8_t>(0, 0), 5);
}

TEST(ImageIo, RejectsFloatImagesAndMissingFiles) {
  EXPECT_THROW(toGray8(cv::Mat(2, 2, CV_32FC1, cv::Scalar(0.5))), std::runtime_error);
  EXPECT_TRUE(readGray8("/nonexistent/x.png").empty());
}

TEST(ImageIo, OnlyTheSupportedFormatsReachTheDecoders) {
  auto ok = [](std::initializer_list<unsigned char> b) {
    const std::vector<unsigned char> v(b);
    return imageFormatSupported(v.data(), v.size());
  };
  EXPECT_TRUE(ok({0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a}));
  EXPECT_TRUE(ok({0xff, 0xd8, 0xff, 0xe0}));
  EXPECT_TRUE(ok({'I', 'I', 0x2a, 0x00}));
  EXPECT_TRUE(ok({'M', 'M', 0x00, 0x2a}));
  EXPECT_TRUE(ok({'B', 'M', 0, 0}));
  EXPECT_TRUE(ok({'P', '5', '\n'}));
  EXPECT_FALSE(ok({0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x00, 0x2d}));  // a broken PNG signature
  EXPECT_FALSE(ok({0x00, 0x00, 0x00, 0x0c, 'j', 'P', ' ', ' '}));   // JPEG 2000
  EXPECT_FALSE(ok({'P', '7'}));
  EXPECT_FALSE(ok({}));
  // fuzz_image's find: a broken PNG signature and "DICM" at byte 128 sent imread to GDCM,
  // which failed an assert() and aborted the process. Now it is simply not an image.
  const std::string dicm =
      std::string(GVIO_SOURCE_DIR) + "/fuzz/regressions/image/gdcm-dicm-assert.png";
  EXPECT_FALSE(imageFileSupported(dicm));
  EXPECT_TRUE(readGray8(dicm).empty());
  // A real PNG, and the same image as JPEG and as BMP, still decode.
  const std::string png = std::string(GVIO_SHARED_DIR) +
                          "/fixtures/euroc/V1_01_static95/mav0/cam0/data/1403715277862142976.png";
  const cv::Mat img = readGray8(png);
  ASSERT_EQ(img.size(), cv::Size(752, 480));
  const std::string dir = ::testing::TempDir();
  for (const char* ext : {".jpg", ".bmp", ".tif", ".pgm"}) {
    const std::string f = dir + "/gvio_image_io" + ext;
    ASSERT_TRUE(cv::imwrite(f, img)) << ext;
    EXPECT_EQ(readGray8(f).size(), img.size()) << ext;
  }
}

}  // namespace
}  // namespace gvio
