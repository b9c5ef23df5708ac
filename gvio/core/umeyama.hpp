#pragma once
// Least-squares similarity between two point sets (Umeyama, "Least-squares estimation of
// transformation parameters between two point patterns", TPAMI 1991). The one alignment of
// gvio: the evaluation's SE(3)/Sim(3) alignment (gvio/eval/ate.cpp) and the back-end
// initializer's rigid frame-to-frame motion (alignPoints, gvio/backend/initializer.cpp).
#include <Eigen/Core>
#include <vector>

#include "gvio/core/lie.hpp"

namespace gvio {

// p_dst = scale * R * p_src + t.
struct Sim3Transform {
  double scale = 1.0;
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();

  Vec3 apply(const Vec3& p) const { return scale * (R * p) + t; }
  // Maps a pose of the source frame into the destination frame: rotation R * R_b, position
  // apply(t_b). (A body pose keeps its metric orientation; only its position is scaled.)
  SE3 apply(const SE3& T_src_b) const {
    return SE3(Quat(R) * T_src_b.so3(), apply(T_src_b.translation()));
  }
  Mat4 matrix() const;  // [sR t; 0 1]
};

// Minimizes sum_i || dst_i - (s R src_i + t) ||^2 over R in SO(3), t, and s > 0 when
// `with_scale` (else s = 1): Umeyama's eqs. (34)-(42). Columns are points. Throws
// std::invalid_argument for fewer than 3 points, different counts, or (with scale) a source
// set with no spread.
Sim3Transform umeyamaAlignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                               bool with_scale);
// The same with a weight w_i >= 0 per pair (sum_i w_i || ... ||^2; the means, variance and
// cross-covariance weighted). Throws as above, also for a weight count that differs or a zero
// total weight.
Sim3Transform umeyamaAlignment(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                               const std::vector<double>& w, bool with_scale);

}  // namespace gvio
