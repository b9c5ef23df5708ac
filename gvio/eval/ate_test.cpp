#include "gvio/eval/ate.hpp"

#include <gtest/gtest.h>

#include <random>

namespace gvio {
namespace {

const std::string kFixtures = std::string(GVIO_SHARED_DIR) + "/fixtures";

// A wavy 3D loop with varying orientation, 100 Hz.
std::vector<StampedPose> loop(int n) {
  std::vector<StampedPose> out;
  for (int i = 0; i < n; ++i) {
    const double a = 0.01 * i;
    const Vec3 p(3.0 * std::cos(a), 2.0 * std::sin(a), 0.5 * std::sin(3.0 * a));
    out.push_back({1000000000000LL + i * 10000000LL, SE3(so3::expQuat(Vec3(0.1 * a, 0.2, a)), p)});
  }
  return out;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(ErrorStats, MatchesHandComputedValues) {
  const ErrorStats s = errorStats({1.0, 2.0, 4.0, 3.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std, as numpy/evo
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(errorStats({3.0, 1.0, 2.0}).median, 2.0);
}

TEST(Ate, Se3MovedTrajectoryGivesBackTheTransformAndZeroError) {
  const auto gt = loop(600);
  const SE3 T_gt_est(so3::expQuat(Vec3(0.3, -0.5, 1.2)), Vec3(5.0, -1.0, 2.0));
  std::vector<StampedPose> est;
  for (const auto& p : gt) est.push_back({p.t + 2000000, T_gt_est.inverse() * p.T_w_b});  // +2 ms
  const AteResult r = evaluateAte(gt, est);
  EXPECT_EQ(r.matched, 600u);
  EXPECT_EQ(r.align, Alignment::kSe3);
  EXPECT_DOUBLE_EQ(r.T_gt_est.scale, 1.0);
  EXPECT_LT((r.T_gt_est.R - T_gt_est.rotation()).norm(), 1e-10);
  EXPECT_LT((r.T_gt_est.t - T_gt_est.translation()).norm(), 1e-10);
  EXPECT_LT(r.trans_m.rmse, 1e-10);
  EXPECT_LT(r.trans_m.max, 1e-10);
  EXPECT_LT(r.rot_deg.max, 1e-6);
  // Unaligned, the same pair is off by the transform.
  EvalOptions none;
  none.align = Alignment::kNone;
  EXPECT_GT(evaluateAte(gt, est, none).trans_m.rmse, 1.0);
}

TEST(Ate, Sim3RecoversScale) {
  const auto gt = loop(500);
  const double s = 0.37;  // a monocular-like scale
  const Mat3 R = so3::exp(Vec3(0.1, 0.2, -2.0));
  const Vec3 t(1.0, 2.0, 3.0);
  std::vector<StampedPose> est;  // p_gt = s R p_est + t  <=>  p_est = R^T (p_gt - t) / s
  for (const auto& p : gt) {
    est.push_back({p.t, SE3(Quat(R.transpose()) * p.T_w_b.so3(),
                            R.transpose() * (p.T_w_b.translation() - t) / s)});
  }
  EvalOptions opt;
  opt.align = Alignment::kSim3;
  const AteResult r = evaluateAte(gt, est, opt);
  EXPECT_NEAR(r.T_gt_est.scale, s, 1e-12);
  EXPECT_LT((r.T_gt_est.R - R).norm(), 1e-10);
  EXPECT_LT((r.T_gt_est.t - t).norm(), 1e-10);
  EXPECT_LT(r.trans_m.rmse, 1e-10);
  EXPECT_LT(r.rot_deg.max, 1e-6);
  // SE(3) cannot absorb the scale.
  EXPECT_GT(evaluateAte(gt, est).trans_m.rmse, 0.5);
}

TEST(Ate, NoAlignmentMeasuresTheRawOffset) {
  const auto gt = loop(100);
  std::vector<StampedPose> est;
  for (const auto& p : gt)
    est.push_back({p.t, SE3(p.T_w_b.so3(), p.T_w_b.translation() + Vec3(0.3, 0.4, 0))});
  EvalOptions opt;
  opt.align = Alignment::kNone;
  const AteResult r = evaluateAte(gt, est, opt);
  EXPECT_NEAR(r.trans_m.rmse, 0.5, 1e-12);
  EXPECT_NEAR(r.trans_m.std, 0.0, 1e-12);
  EXPECT_TRUE(r.T_gt_est.R.isIdentity());
}

TEST(Ate, GaussianNoiseGivesTheExpectedRmse) {
  const auto gt = loop(20000);
  std::mt19937 rng(11);
  const double sigma = 0.01;  // per axis
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<StampedPose> est;
  for (const auto& p : gt) {
    est.push_back({p.t, SE3(p.T_w_b.so3(), p.T_w_b.translation() + Vec3(g(rng), g(rng), g(rng)))});
  }
  const AteResult r = evaluateAte(gt, est);
  // E|e|^2 = 3 sigma^2; the 6 alignment dof remove a negligible 6/(3n) of it. The RMSE
  // estimate over 60000 squared components has ~0.3 % relative spread.
  EXPECT_NEAR(r.trans_m.rmse, std::sqrt(3.0) * sigma, 0.015 * std::sqrt(3.0) * sigma);
  // Mean of a chi(3) variable: 2 sqrt(2/pi) sigma.
  EXPECT_NEAR(r.trans_m.mean, 2.0 * std::sqrt(2.0 / M_PI) * sigma, 0.015 * sigma * 1.6);
}

TEST(Ate, TooFewMatchesIsAnError) {
  const auto gt = loop(100);
  std::vector<StampedPose> est = {gt[10], gt[20]};
  est.push_back({gt.back().t + 1000000000LL, gt.back().T_w_b});  // 1 s after the end
  const std::string msg = errorOf([&] { evaluateAte(gt, est); });
  EXPECT_NE(msg.find("only 2 of 3 estimated poses"), std::string::npos) << msg;
  est.push_back(gt[30]);
  EXPECT_EQ(evaluateAte(gt, est).matched, 3u);
}

// A near-static estimate (millimetre jitter around a point, uncorrelated with the 6 m loop):
// the best sim3 fit explains ~0.1% of the ground truth's variance (sample correlation ~1/sqrt(n));
// sim3 would shrink it to scale ~0 and report an ATE of the ground truth's own spread; that is
// an error naming the degenerate alignment, while se3 still evaluates it.
TEST(Ate, DegenerateSim3AlignmentIsAnError) {
  const auto gt = loop(1000);
  std::vector<StampedPose> est = gt;
  std::mt19937 rng(3);
  std::normal_distribution<double> jitter(0.0, 1e-3);
  for (auto& p : est) p.T_w_b = SE3(p.T_w_b.so3(), Vec3(jitter(rng), jitter(rng), jitter(rng)));
  EvalOptions sim3;
  sim3.align = Alignment::kSim3;
  const std::string msg = errorOf([&] { evaluateAte(gt, est, sim3); });
  EXPECT_EQ(msg.rfind("alignment failed: umeyamaAlignment: degenerate sim3 alignment: scale ", 0), 0u)
      << msg;
  EXPECT_NE(msg.find("does not follow the target's motion"), std::string::npos) << msg;
  EXPECT_GT(evaluateAte(gt, est).trans_m.rmse, 1.0);  // se3: the estimate is simply wrong
  // A genuinely scaled estimate (x0.01) is not degenerate: sim3 recovers scale 100.
  std::vector<StampedPose> small = gt;
  for (auto& p : small) p.T_w_b = SE3(p.T_w_b.so3(), 0.01 * p.T_w_b.translation());
  const AteResult r = evaluateAte(gt, small, sim3);
  EXPECT_NEAR(r.T_gt_est.scale, 100.0, 1e-6);
  EXPECT_LT(r.trans_m.rmse, 1e-9);
}

// The independent check against evo (numbers from the fixture's README):
// evo_ape tum fr2_desk_groundtruth.txt fr2_desk_ORB.txt --align
TEST(Ate, AgreesWithEvoOnTumFr2Desk) {
  const auto gt = readTrajectory(kFixtures + "/eval/tum_fr2_desk/fr2_desk_groundtruth.txt");
  const auto est = readTrajectory(kFixtures + "/eval/tum_fr2_desk/fr2_desk_ORB.txt");
  const AteResult r = evaluateAte(gt, est);
  EXPECT_EQ(r.matched, 2174u);
  EXPECT_NEAR(r.trans_m.rmse, 0.008119, 1e-5);
  EXPECT_NEAR(r.trans_m.mean, 0.007492, 1e-5);
  EXPECT_NEAR(r.trans_m.median, 0.007415, 1e-5);
  EXPECT_NEAR(r.trans_m.std, 0.003129, 1e-5);
  EXPECT_NEAR(r.trans_m.max, 0.024300, 1e-5);
  std::printf("fr2_desk: matched %zu rmse %.9f mean %.9f median %.9f std %.9f max %.9f\n",
              r.matched, r.trans_m.rmse, r.trans_m.mean, r.trans_m.median, r.trans_m.std,
              r.trans_m.max);
}

// The second independent check: TUM's evaluate_ate.py (greedy one-to-one pairs within
// 0.02 s) reports RMSE 0.008144 m over 2223 pairs (fixture README).
TEST(Ate, AgreesWithTumsEvaluateAteOnFr2Desk) {
  const auto gt = readTrajectory(kFixtures + "/eval/tum_fr2_desk/fr2_desk_groundtruth.txt");
  const auto est = readTrajectory(kFixtures + "/eval/tum_fr2_desk/fr2_desk_ORB.txt");
  EvalOptions opt;
  opt.association = AssociationRule::kTumGreedy;
  opt.max_dt_s = 0.02;
  const AteResult r = evaluateAte(gt, est, opt);
  EXPECT_EQ(r.matched, 2223u);
  EXPECT_NEAR(r.trans_m.rmse, 0.008144, 1e-5);
  std::printf("fr2_desk (tum rule): matched %zu rmse %.9f\n", r.matched, r.trans_m.rmse);
}

TEST(Ate, EurocGroundTruthCsvAgainstItselfIsZero) {
  const auto gt =
      readTrajectory(kFixtures + "/euroc/V1_01_static95/mav0/state_groundtruth_estimate0/data.csv");
  const AteResult r = evaluateAte(gt, gt);
  EXPECT_EQ(r.matched, gt.size());
  EXPECT_EQ(r.matched, 2895u);
  EXPECT_LT(r.trans_m.rmse, 1e-9);
}

TEST(Ate, EurocCsvGroundTruthAgreesWithTheSameTrajectoryInTumFormat) {
  // euroc-gt/V1_01_easy.txt holds the same (OpenVINS re-computed) V1_01 ground truth as the
  // fixture's CSV, written as TUM with 5-decimal stamps (10 us) and 6-decimal positions: the
  // two readers and the association must line them up to that rounding.
  const auto csv =
      readTrajectory(kFixtures + "/euroc/V1_01_static95/mav0/state_groundtruth_estimate0/data.csv");
  const auto tum = readTrajectory(kFixtures + "/euroc-gt/V1_01_easy.txt");
  const AteResult r = evaluateAte(tum, csv);
  EXPECT_EQ(r.matched, csv.size());
  EXPECT_LT(r.trans_m.rmse, 2e-6);
  EXPECT_NEAR(r.T_gt_est.t.norm(), 0.0, 1e-5);
  // A 0.1 s shift in time is a visible error for this moving trajectory.
  std::vector<StampedPose> shifted = csv;
  for (auto& p : shifted) p.t += 100000000LL;
  EvalOptions opt;
  opt.max_dt_s = 0.01;
  EXPECT_GT(evaluateAte(tum, shifted, opt).trans_m.rmse, 0.01);
}

TEST(Rpe, ScaleErrorGivesProportionalTranslationError) {
  std::vector<StampedPose> gt, est;
  for (int i = 0; i < 200; ++i) {  // straight line, 0.125 m steps (exact in binary)
    const Vec3 p(0.125 * i, 0, 0);
    gt.push_back({i * 100000000LL, SE3(Quat::Identity(), p)});
    est.push_back({i * 100000000LL, SE3(Quat::Identity(), 1.01 * p)});
  }
  const auto r = evaluateRpe(gt, est, {1.0, 5.0});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].trans_m.count, 200u - 8u);
  EXPECT_NEAR(r[0].trans_m.rmse, 0.01, 1e-12);
  EXPECT_NEAR(r[0].trans_mean_pct, 1.0, 1e-10);
  EXPECT_NEAR(r[1].trans_m.max, 0.05, 1e-12);
  EXPECT_EQ(r[1].trans_m.count, 200u - 40u);
  EXPECT_NEAR(r[0].rot_deg.max, 0.0, 1e-12);
}

TEST(Rpe, YawDriftGivesProportionalRotationError) {
  std::vector<StampedPose> gt, est;
  for (int i = 0; i < 100; ++i) {
    const Vec3 p(0.125 * i, 0, 0);
    gt.push_back({i * 100000000LL, SE3(Quat::Identity(), p)});
    est.push_back({i * 100000000LL, SE3(so3::expQuat(Vec3(0, 0, 0.001 * i)), p)});
  }
  const auto r = evaluateRpe(gt, est, {1.0});
  EXPECT_NEAR(r[0].rot_deg.mean, 0.008 * 180.0 / M_PI, 1e-9);  // 8 steps of 1 mrad
  EXPECT_NEAR(r[0].rot_deg.max, 0.008 * 180.0 / M_PI, 1e-9);
}

TEST(Rpe, ComputedThroughEvaluateAteWhenAsked) {
  const auto gt = loop(400);
  EvalOptions opt;
  opt.rpe_deltas_m = {0.5, 1.0};
  const AteResult r = evaluateAte(gt, gt, opt);
  ASSERT_EQ(r.rpe.size(), 2u);
  EXPECT_GT(r.rpe[1].trans_m.count, 100u);
  EXPECT_LT(r.rpe[1].trans_m.max, 1e-12);
  EXPECT_THROW(evaluateRpe(gt, gt, {0.0}), std::invalid_argument);
}

TEST(Alignment, ParsesNames) {
  EXPECT_EQ(parseAlignment("SE3"), Alignment::kSe3);
  EXPECT_EQ(parseAlignment("sim3"), Alignment::kSim3);
  EXPECT_EQ(parseAlignment("none"), Alignment::kNone);
  EXPECT_THROW(parseAlignment("affine"), std::invalid_argument);
  EXPECT_EQ(alignmentName(Alignment::kSim3), "sim3");
}

}  // namespace
}  // namespace gvio
