#pragma once
// map.ply in the layout of the original 3D Gaussian Splatting implementation (and what its
// viewers and the common web viewers read): binary little endian, one `vertex` element with
// float properties, in this order:
//   x y z  nx ny nz (zeros)  f_dc_0 f_dc_1 f_dc_2  f_rest_0 .. f_rest_44 (zeros, SH degree 3)
//   opacity (logit)  scale_0 scale_1 scale_2 (natural log)  rot_0 rot_1 rot_2 rot_3 (w x y z)
#include <string>
#include <vector>

#include "gvio/mapping/gaussian.hpp"

namespace gvio {

constexpr int kPlyRestCoeffs = 45;

// Writes to `path` + ".tmp" and renames, so an interrupted write never looks whole. Throws
// std::runtime_error naming the file when it cannot be written.
void writeGaussianPly(const std::string& path, const std::vector<Gaussian>& gaussians);

// Reads a binary little-endian PLY with (at least) x y z, f_dc_0..2, opacity, scale_0..2 and
// rot_0..3 as float properties, in any order (other float/double/uchar/int properties are
// skipped). Opacity goes through the sigmoid, scales through exp, the quaternion is
// normalized. Throws std::runtime_error naming the file and the problem.
std::vector<Gaussian> readGaussianPly(const std::string& path);

}  // namespace gvio
