#pragma once
// Ground truth for scoring a front-end on simulated data: per-frame depth images and the exact
// stereo / temporal correspondences they imply.
//
// Depth file (`mav0/truth/depth/<ns>.bin`, written with `gvio sim --truth`), little-endian:
//   bytes 0-3   magic "GVD1"
//   bytes 4-7   int32 width
//   bytes 8-11  int32 height
//   bytes 12-15 uint32 reserved (0)
//   then width * height float32, row-major: z (metres) of the surface seen at the pixel centre,
//   in the left camera (cam0) frame; 0 where the ray hits nothing (sky).
#include <opencv2/core.hpp>
#include <string>

#include "gvio/core/calibration.hpp"

namespace gvio::sim {

void writeDepthImage(const std::string& path, const cv::Mat& depth);  // CV_32F
// Throws std::runtime_error naming the file on a bad magic, size or truncated data.
cv::Mat readDepthImage(const std::string& path);

// Depth at a sub-pixel position: exact at pixel centres; elsewhere bilinear in inverse depth
// when the four neighbours agree within 2% (false at depth edges, sky or outside the image).
bool depthAt(const cv::Mat& depth, const Vec2& uv, double* z);

// Where the surface point seen at uv_left appears in the right camera (z_l^T E z_r = 0 by
// construction). False if the depth is invalid or the point projects outside the right image.
// Occlusion in the right view is not checked (only the left depth is stored).
bool trueStereoMatch(const cv::Mat& depth_left, const Vec2& uv_left, const StereoCalibration& rig,
                     Vec2* uv_right, Vec3* p_c0 = nullptr);

// Where the point seen at uv_a in frame a (camera pose T_w_c_a) appears in frame b. With
// depth_b it also rejects points occluded in b (depth mismatch > 1% + 1 cm). Valid for the
// static world only (moving bodies: see the dynamic masks).
bool trueTemporalMatch(const cv::Mat& depth_a, const Vec2& uv_a, const SE3& T_w_c_a,
                       const SE3& T_w_c_b, const CameraModel& cam, Vec2* uv_b,
                       const cv::Mat* depth_b = nullptr);

}  // namespace gvio::sim
