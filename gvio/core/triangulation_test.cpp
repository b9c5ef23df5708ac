#include "gvio/core/triangulation.hpp"

#include <gtest/gtest.h>

namespace gvio {
namespace {

TEST(TriangulateMidpoint, ExactForConsistentRays) {
  // A 0.11 m stereo baseline, camera 1 turned 2 degrees about y.
  const SE3 T_c0_c1(so3::exp(Vec3(0.0, 0.035, 0.0)), Vec3(0.11, 0.001, -0.002));
  for (const Vec3& p :
       {Vec3(0.3, -0.2, 2.0), Vec3(-1.0, 0.5, 6.0), Vec3(0.0, 0.0, 0.5), Vec3(2.0, 1.0, 40.0)}) {
    const Vec3 f0 = p.normalized(), f1 = (T_c0_c1.inverse() * p).normalized();
    Vec3 q;
    ASSERT_TRUE(triangulateMidpoint(T_c0_c1, f0, f1, &q));
    EXPECT_LT((q - p).norm(), 1e-9 * p.norm()) << p.transpose();
    double s0 = 0.0, s1 = 0.0;
    ASSERT_TRUE(closestRayPoints(T_c0_c1, f0, f1, &s0, &s1));
    EXPECT_NEAR(s0, p.norm(), 1e-9 * p.norm());
    EXPECT_NEAR(s1, (T_c0_c1.inverse() * p).norm(), 1e-9 * p.norm());
  }
}

TEST(TriangulateMidpoint, MidpointOfSkewRaysAndParallelRaysRefused) {
  // The x axis through the origin and a line parallel to y through t = (2, -5, 1): closest
  // points (2, 0, 0) and (2, 0, 1), at s0 = 2 and s1 = 5.
  const SE3 T(Mat3::Identity(), Vec3(2, -5, 1));
  Vec3 p;
  ASSERT_TRUE(triangulateMidpoint(T, Vec3(1, 0, 0), Vec3(0, 1, 0), &p));
  EXPECT_NEAR((p - Vec3(2, 0, 0.5)).norm(), 0.0, 1e-12);
  double s0 = 0.0, s1 = 0.0;
  ASSERT_TRUE(closestRayPoints(T, Vec3(1, 0, 0), Vec3(0, 1, 0), &s0, &s1));
  EXPECT_NEAR(s0, 2.0, 1e-12);
  EXPECT_NEAR(s1, 5.0, 1e-12);
  EXPECT_FALSE(triangulateMidpoint(T, Vec3(1, 0, 0), Vec3(1, 0, 0), &p));
  // A point behind camera 0 gives a negative length (the caller's to refuse).
  const SE3 Tb(Mat3::Identity(), Vec3(0.1, 0, 0));
  const Vec3 behind(0.5, 0.0, -2.0);
  ASSERT_TRUE(closestRayPoints(Tb, behind.normalized(), (behind - Tb.translation()).normalized(),
                               &s0, &s1));
  EXPECT_NEAR(s0, behind.norm(), 1e-9);  // along +f0: the ray was given towards the point
  ASSERT_TRUE(closestRayPoints(Tb, -behind.normalized(), -(behind - Tb.translation()).normalized(),
                               &s0, &s1));
  EXPECT_LT(s0, 0.0);
}

}  // namespace
}  // namespace gvio
