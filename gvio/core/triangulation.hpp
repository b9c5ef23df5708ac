#pragma once
// The two-ray triangulation that every module uses (front-end depth gate, back-end landmark
// creation and initializer, Gaussian-map initialization; the map then refines the point by
// maximum likelihood, gvio/mapping/triangulation.hpp).
#include "gvio/core/lie.hpp"

namespace gvio {

// Rays from camera 0's centre along f0 (camera 0 frame) and from camera 1's centre along f1
// (camera 1 frame), T_c0_c1 mapping camera 1 into camera 0. The least-squares ray parameters
// of s0 f0 ~= t + s1 R f1 (the closest points of the two lines), by column-pivoting QR. False
// when the rays are parallel (rank < 2). s0, s1 are the lengths along f0, f1 (depths for unit
// bearings); either may be negative (a point behind that camera): callers check.
bool closestRayPoints(const SE3& T_c0_c1, const Vec3& f0, const Vec3& f1, double* s0, double* s1);

// The midpoint of those closest points, in camera 0. False for parallel rays.
bool triangulateMidpoint(const SE3& T_c0_c1, const Vec3& f0, const Vec3& f1, Vec3* p_c0);

}  // namespace gvio
