#include "gvio/io/image_io.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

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

}  // namespace
}  // namespace gvio
