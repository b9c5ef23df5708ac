#include "gvio/frontend/stereo_verifier.hpp"

#include <gtest/gtest.h>

#include <random>

#include "gvio/frontend/frontend_test_util.hpp"

namespace gvio {
namespace {

struct SyntheticMatch {
  Vec2 uv_l, uv_r;  // noise-free projections
  Vec2 epi_dir;     // unit direction of the epipolar curve in the right image at uv_r
  double depth;
};

// Random 3D points (depth 1-20 m) seen by both real EuRoC cameras (distortion included).
std::vector<SyntheticMatch> syntheticMatches(int n, unsigned seed) {
  const StereoCalibration& calib = test::eurocStereo();
  const SE3 T_c1_c0 = calib.T_c1_c0();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(5, 746), v(5, 474), d(1.0, 20.0);
  std::vector<SyntheticMatch> out;
  while (static_cast<int>(out.size()) < n) {
    SyntheticMatch m;
    m.uv_l = Vec2(u(rng), v(rng));
    m.depth = d(rng);
    Vec3 z;
    if (!calib.camera(0).unproject(m.uv_l, &z)) continue;
    const Vec3 p = m.depth * z / z.z();
    Vec2 far;
    if (!calib.camera(1).project(T_c1_c0 * p, &m.uv_r) ||
        !calib.camera(1).project(T_c1_c0 * (1.05 * p), &far) ||
        !calib.camera(1).inImage(m.uv_r, 20))
      continue;
    m.epi_dir = (far - m.uv_r).normalized();
    out.push_back(m);
  }
  return out;
}

TEST(EpipolarResidual, ZeroForTrueMatchesOnTheRealRig) {
  const StereoCalibration& calib = test::eurocStereo();
  const Mat3 E = calib.essential();
  for (const SyntheticMatch& m : syntheticMatches(300, 1)) {
    Vec3 zl, zr;
    ASSERT_TRUE(calib.camera(0).unproject(m.uv_l, &zl));
    ASSERT_TRUE(calib.camera(1).unproject(m.uv_r, &zr));
    EXPECT_LT(epipolarResidual(E, zl, zr, false), 1e-8);
    EXPECT_LT(epipolarResidual(E, zl, zr, true), 1e-7);
  }
}

TEST(EpipolarResidual, NormalizedResidualIsTheAngleToTheEpipolarPlane) {
  // Rig: right camera 0.11 m along +x, no rotation; E = [t]x R with t = T_c0_c1 translation.
  const Mat3 E = so3::hat(Vec3(0.11, 0, 0));
  const Vec3 zr = Vec3(0.2, -0.1, 1.0).normalized();
  const Vec3 zl_in_plane = (Vec3(0.2, -0.1, 1.0) * 3.0 + Vec3(0.11, 0, 0)).normalized();
  EXPECT_LT(epipolarResidual(E, zl_in_plane, zr, true), 1e-12);
  const Vec3 normal = (E * zr).normalized();
  for (double a : {1e-3, 5e-3, 0.02}) {
    // Tilt z_l out of the plane about an axis inside it.
    const Vec3 axis = normal.cross(zl_in_plane).normalized();
    const Vec3 zl = so3::exp(a * axis) * zl_in_plane;
    EXPECT_NEAR(epipolarResidual(E, zl, zr, true), std::sin(a), 1e-9);
    EXPECT_NEAR(epipolarResidual(E, zl, zr, false), std::sin(a) * (E * zr).norm(), 1e-9);
  }
}

TEST(TriangulateMidpoint, ExactForConsistentStereoRaysOfTheEurocRig) {
  const StereoCalibration& calib = test::eurocStereo();
  const SE3 T_c0_c1 = calib.T_c1_c0().inverse();
  for (const SyntheticMatch& m : syntheticMatches(100, 2)) {
    Vec3 zl, zr, p;
    calib.camera(0).unproject(m.uv_l, &zl);
    calib.camera(1).unproject(m.uv_r, &zr);
    ASSERT_TRUE(triangulateMidpoint(T_c0_c1, zl, zr, &p));
    EXPECT_NEAR(p.z(), m.depth, 1e-6 * m.depth);
  }
}

TEST(StereoVerifier, KeepsCorrectAndRejectsWrongMatches) {
  const StereoVerifier ver(VerifierConfig{}, test::eurocStereo());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);  // px, on both images
  std::uniform_real_distribution<double> off(3.0, 15.0), along(-15.0, 15.0), ang(0, 2 * M_PI);
  std::uniform_real_distribution<double> ru(0, 751), rv(0, 479);
  std::uniform_int_distribution<int> sign(0, 1);
  const auto matches = syntheticMatches(3000, 3);
  VerifyCounts correct, perp, random_px, random_dir;
  for (const SyntheticMatch& m : matches) {
    const Vec2 nl(noise(rng), noise(rng)), nr(noise(rng), noise(rng));
    correct.add(ver.verify(m.uv_l + nl, m.uv_r + nr, -1.0));
    // Wrong match off the epipolar curve by >= 3 px (plus any shift along it).
    const Vec2 n(-m.epi_dir.y(), m.epi_dir.x());
    const Vec2 wrong = m.uv_r + (sign(rng) ? 1 : -1) * off(rng) * n + along(rng) * m.epi_dir;
    perp.add(ver.verify(m.uv_l + nl, wrong + nr, -1.0));
    // A wrong association: any pixel of the right image.
    random_px.add(ver.verify(m.uv_l + nl, Vec2(ru(rng), rv(rng)), -1.0));
    // A random-direction offset of 3-15 px: the part along the epipolar line is invisible
    // to eq. 7, only the depth check can catch it.
    const double a = ang(rng);
    random_dir.add(ver.verify(m.uv_l + nl, m.uv_r + nr + off(rng) * Vec2(cos(a), sin(a)), -1.0));
  }
  const double keep = double(correct.accepted) / correct.checked;
  const double rej_perp = 1.0 - double(perp.accepted) / perp.checked;
  const double rej_rand = 1.0 - double(random_px.accepted) / random_px.checked;
  const double rej_dir = 1.0 - double(random_dir.accepted) / random_dir.checked;
  std::printf("correct kept %.2f%% | rejected: off-line >= 3 px %.2f%%, random pixel %.2f%%, "
              "random direction 3-15 px %.2f%% (epipolar %d, depth %d)\n",
              100 * keep, 100 * rej_perp, 100 * rej_rand, 100 * rej_dir,
              random_dir.rejected_epipolar, random_dir.rejected_depth);
  EXPECT_GE(keep, 0.98);
  EXPECT_GE(rej_perp, 0.95);
  EXPECT_GE(rej_rand, 0.95);
  EXPECT_GE(rej_dir, 0.6);
  EXPECT_EQ(correct.checked, static_cast<int>(matches.size()));
}

TEST(StereoVerifier, StagesFollowTheMode) {
  const StereoCalibration& calib = test::eurocStereo();
  const SyntheticMatch m = syntheticMatches(1, 4)[0];
  const Vec2 off_line = m.uv_r + 10.0 * Vec2(-m.epi_dir.y(), m.epi_dir.x());
  VerifierConfig cfg;
  StereoVerifier full(cfg, calib);
  double r = 0;
  EXPECT_EQ(full.verify(m.uv_l, m.uv_r, 0.1, &r), MatchVerdict::kAccepted);
  EXPECT_LT(r, 1e-7);
  EXPECT_EQ(full.verify(m.uv_l, m.uv_r, cfg.eps_net), MatchVerdict::kRejectedUncertainty);
  EXPECT_EQ(full.verify(m.uv_l, m.uv_r, -1.0), MatchVerdict::kAccepted);  // no sigma: no gate
  EXPECT_EQ(full.verify(m.uv_l, off_line, 0.1, &r), MatchVerdict::kRejectedEpipolar);
  EXPECT_GT(r, cfg.eps_geo);
  EXPECT_EQ(full.verify(m.uv_l, Vec2(std::nan(""), 1), 0.1), MatchVerdict::kInvalid);
  // On the epipolar line but beyond the point at infinity (negative disparity): depth check.
  Vec3 z;
  Vec2 uv_inf;
  ASSERT_TRUE(calib.camera(0).unproject(m.uv_l, &z));
  ASSERT_TRUE(calib.camera(1).project(calib.T_c1_c0().rotation() * z, &uv_inf));
  const Vec2 behind = uv_inf + 4.0 * (uv_inf - m.uv_r).normalized();
  EXPECT_EQ(full.verify(m.uv_l, uv_inf - 4.0 * (uv_inf - m.uv_r).normalized(), 0.1),
            MatchVerdict::kAccepted);
  EXPECT_EQ(full.verify(m.uv_l, behind, 0.1), MatchVerdict::kRejectedDepth);
  cfg.depth_check = false;
  EXPECT_EQ(StereoVerifier(cfg, calib).verify(m.uv_l, behind, 0.1), MatchVerdict::kAccepted);

  cfg.mode = "uncertainty";
  StereoVerifier unc(cfg, calib);
  EXPECT_EQ(unc.verify(m.uv_l, off_line, 0.1), MatchVerdict::kAccepted);
  EXPECT_EQ(unc.verify(m.uv_l, off_line, 0.9), MatchVerdict::kRejectedUncertainty);
  cfg.mode = "none";
  cfg.depth_check = true;
  StereoVerifier none(cfg, calib);
  EXPECT_EQ(none.verify(m.uv_l, behind, 0.99), MatchVerdict::kAccepted);
  cfg.mode = "epipolar-only";
  EXPECT_THROW(StereoVerifier(cfg, calib), std::invalid_argument);
}

TEST(VerifyCounts, CountsEveryStage) {
  VerifyCounts c, d;
  for (MatchVerdict v : {MatchVerdict::kAccepted, MatchVerdict::kAccepted, MatchVerdict::kInvalid,
                         MatchVerdict::kRejectedUncertainty, MatchVerdict::kRejectedEpipolar,
                         MatchVerdict::kRejectedDepth})
    c.add(v);
  EXPECT_EQ(c.checked, 6);
  EXPECT_EQ(c.accepted, 2);
  EXPECT_EQ(c.invalid + c.rejected_uncertainty + c.rejected_epipolar + c.rejected_depth, 4);
  d += c;
  d += c;
  EXPECT_EQ(d.checked, 12);
  EXPECT_EQ(d.rejected_depth, 2);
  EXPECT_STREQ(verdictName(MatchVerdict::kRejectedEpipolar), "epipolar");
}

}  // namespace
}  // namespace gvio
