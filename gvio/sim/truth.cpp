#include "gvio/sim/truth.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace gvio::sim {

void writeDepthImage(const std::string& path, const cv::Mat& depth) {
  if (depth.type() != CV_32F) throw std::invalid_argument(path + ": depth must be CV_32F");
  std::ofstream o(path, std::ios::binary);
  if (!o) throw std::runtime_error(path + ": cannot write file");
  const int32_t hdr[3] = {depth.cols, depth.rows, 0};
  o.write("GVD1", 4);
  o.write(reinterpret_cast<const char*>(hdr), sizeof(hdr));
  for (int y = 0; y < depth.rows; ++y)
    o.write(reinterpret_cast<const char*>(depth.ptr<float>(y)), depth.cols * sizeof(float));
  if (!o) throw std::runtime_error(path + ": write failed");
}

cv::Mat readDepthImage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open depth file");
  char magic[4];
  int32_t hdr[3];
  in.read(magic, 4);
  in.read(reinterpret_cast<char*>(hdr), sizeof(hdr));
  if (!in || std::memcmp(magic, "GVD1", 4) != 0)
    throw std::runtime_error(path + ": not a gvio depth file (magic GVD1 expected)");
  if (hdr[0] <= 0 || hdr[1] <= 0 || hdr[0] > 100000 || hdr[1] > 100000)
    throw std::runtime_error(path + ": bad depth image size");
  cv::Mat d(hdr[1], hdr[0], CV_32F);
  in.read(reinterpret_cast<char*>(d.data), static_cast<std::streamsize>(d.total() * 4));
  if (!in) throw std::runtime_error(path + ": truncated depth data");
  return d;
}

bool depthAt(const cv::Mat& depth, const Vec2& uv, double* z) {
  const double fx = std::floor(uv.x()), fy = std::floor(uv.y());
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const double ax = uv.x() - fx, ay = uv.y() - fy;
  if (x0 < 0 || y0 < 0 || x0 >= depth.cols || y0 >= depth.rows) return false;
  if (ax == 0.0 && ay == 0.0) {
    const float v = depth.at<float>(y0, x0);
    *z = v;
    return v > 0.0f && std::isfinite(v);
  }
  if (x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) return false;
  const double d[4] = {depth.at<float>(y0, x0), depth.at<float>(y0, x0 + 1),
                       depth.at<float>(y0 + 1, x0), depth.at<float>(y0 + 1, x0 + 1)};
  double lo = d[0], hi = d[0];
  for (double v : d) {
    if (!(v > 0.0) || !std::isfinite(v)) return false;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (hi > 1.02 * lo) return false;
  const double inv =
      (1 - ax) * (1 - ay) / d[0] + ax * (1 - ay) / d[1] + (1 - ax) * ay / d[2] + ax * ay / d[3];
  *z = 1.0 / inv;
  return true;
}

namespace {
bool backProject(const cv::Mat& depth, const Vec2& uv, const CameraModel& cam, Vec3* p) {
  double z;
  Vec3 b;
  if (!depthAt(depth, uv, &z) || !cam.unproject(uv, &b) || b.z() <= 1e-9) return false;
  *p = b * (z / b.z());
  return true;
}
}  // namespace

bool trueStereoMatch(const cv::Mat& depth_left, const Vec2& uv_left, const StereoCalibration& rig,
                     Vec2* uv_right, Vec3* p_c0) {
  Vec3 p;
  if (!backProject(depth_left, uv_left, rig.camera(0), &p)) return false;
  if (p_c0) *p_c0 = p;
  return rig.camera(1).project(rig.T_c1_c0() * p, uv_right) && rig.camera(1).inImage(*uv_right);
}

bool trueTemporalMatch(const cv::Mat& depth_a, const Vec2& uv_a, const SE3& T_w_c_a,
                       const SE3& T_w_c_b, const CameraModel& cam, Vec2* uv_b,
                       const cv::Mat* depth_b) {
  Vec3 p_a;
  if (!backProject(depth_a, uv_a, cam, &p_a)) return false;
  const Vec3 p_b = T_w_c_b.inverse() * (T_w_c_a * p_a);
  if (!cam.project(p_b, uv_b) || !cam.inImage(*uv_b)) return false;
  if (depth_b) {
    const cv::Point q(static_cast<int>(std::lround(uv_b->x())),
                      static_cast<int>(std::lround(uv_b->y())));
    const float zb = depth_b->at<float>(q);
    if (!(zb > 0.0f) || std::abs(zb - p_b.z()) > 0.01 * p_b.z() + 0.01) return false;
  }
  return true;
}

}  // namespace gvio::sim
