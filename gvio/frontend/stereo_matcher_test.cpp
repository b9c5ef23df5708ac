#include "gvio/frontend/stereo_matcher.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "gvio/frontend/frontend_test_util.hpp"
#include "gvio/frontend/grid_detector.hpp"
#include "gvio/frontend/stereo_verifier.hpp"

namespace gvio {
namespace {

std::vector<Vec2> detectLeft(const cv::Mat& img) {
  GridDetector det(DetectorConfig{});
  std::vector<Vec2> uv;
  for (const auto& p : det.detect(img, {})) uv.emplace_back(p.x, p.y);
  return uv;
}

// A slanted plane seen by a rectified pair: the left pixel u appears at u' = (1-b) u - a in
// the right image (disparity a + b u). right(x, y) = left((x + a) / (1 - b), y).
struct PlanarPair {
  cv::Mat left, right;
  double a = 14.3, b = 0.02;
  Vec2 truth(const Vec2& uv) const { return Vec2((1 - b) * uv.x() - a, uv.y()); }
};
PlanarPair planarPair(const cv::Mat& img) {
  PlanarPair p;
  p.left = img;
  cv::Mat mx(img.size(), CV_32FC1), my(img.size(), CV_32FC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      mx.at<float>(y, x) = static_cast<float>((x + p.a) / (1 - p.b));
      my.at<float>(y, x) = static_cast<float>(y);
    }
  cv::remap(img, p.right, mx, my, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return p;
}

struct MatchError {
  double median = 0, p90 = 0, valid = 0;
};
MatchError planarError(StereoMatcher& m, const PlanarPair& pair) {
  const auto uv = detectLeft(pair.left);
  const StereoMatches r = m.match({pair.left, pair.right}, uv);
  std::vector<double> err;
  for (size_t i = 0; i < uv.size(); ++i) {
    const Vec2 t = pair.truth(uv[i]);
    if (t.x() < 30 || !r.valid[i]) continue;  // truth outside the right image
    err.push_back((r.uv_right[i] - t).norm());
  }
  MatchError e;
  e.valid = double(err.size()) / uv.size();
  e.median = test::median(err);
  std::sort(err.begin(), err.end());
  e.p90 = err.empty() ? 0 : err[err.size() * 9 / 10];
  return e;
}

TEST(StereoMatcher, ErrorOnAKnownPlanarDisparity) {
  const auto frames = test::inflightFrames();
  const PlanarPair pair = planarPair(frames[0].left);
  FrontendConfig cfg;
  // A rectified synthetic pair: the KLT guess from the real rig would not help here.
  cfg.stereo.klt_init_depth_m = 0.0;
  for (const std::string name : {"klt", "dense", "dense-medium"}) {
    cfg.dense.preset = name == "dense-medium" ? "medium" : "fast";
    auto m = makeStereoMatcher(name == "klt" ? "klt" : "dense", cfg, test::eurocStereo());
    const MatchError e = planarError(*m, pair);
    std::printf("%-5s planar stereo: median error %.3f px, p90 %.3f px, valid %.1f%%\n",
                name.c_str(), e.median, e.p90, 100 * e.valid);
    EXPECT_LT(e.median, name == "klt" ? 0.1 : 0.5);
    EXPECT_GT(e.valid, 0.8);
  }
}

TEST(StereoMatcher, RealInflightPairsPassTheEpipolarCheckWithPlausibleDepth) {
  const auto frames = test::inflightFrames();
  const StereoCalibration& calib = test::eurocStereo();
  VerifierConfig vcfg;
  vcfg.depth_check = false;  // report depth separately
  const StereoVerifier ver(vcfg, calib);
  const SE3 T_c0_c1 = calib.T_c1_c0().inverse();
  FrontendConfig cfg;
  for (const std::string name : {"klt", "dense"}) {
    auto m = makeStereoMatcher(name, cfg, calib);
    int n = 0, valid = 0, pass = 0;
    std::vector<double> depth, unc_pass, unc_fail;
    for (size_t k = 0; k < frames.size(); k += 3) {
      const auto uv = detectLeft(frames[k].left);
      const StereoMatches r = m->match({frames[k].left, frames[k].right}, uv);
      for (size_t i = 0; i < uv.size(); ++i) {
        ++n;
        if (!r.valid[i]) continue;
        ++valid;
        const bool ok = ver.verify(uv[i], r.uv_right[i], -1.0) == MatchVerdict::kAccepted;
        pass += ok;
        if (!r.uncertainty.empty()) (ok ? unc_pass : unc_fail).push_back(r.uncertainty[i]);
        Vec3 zl, zr, p;
        if (ok && calib.camera(0).unproject(uv[i], &zl) &&
            calib.camera(1).unproject(r.uv_right[i], &zr) &&
            triangulateMidpoint(T_c0_c1, zl, zr, &p))
          depth.push_back(p.z());
      }
    }
    const double med_depth = test::median(depth);
    std::sort(depth.begin(), depth.end());
    const double d10 = depth[depth.size() / 10], d90 = depth[depth.size() * 9 / 10];
    std::printf("%-5s real stereo: %d features, valid %.1f%%, epipolar pass %.1f%% of valid, "
                "depth p10/p50/p90 %.2f/%.2f/%.2f m",
                name.c_str(), n, 100.0 * valid / n, 100.0 * pass / valid, d10, med_depth, d90);
    if (!unc_pass.empty())
      std::printf(", median sigma_hat pass %.3f fail %.3f", test::median(unc_pass),
                  test::median(unc_fail));
    std::printf("\n");
    EXPECT_GT(double(valid) / n, 0.7);
    EXPECT_GT(double(pass) / valid, 0.85);
    // V1_01 is a ~8 x 8 m room: the scene lies between ~1 and ~8 m of the camera.
    EXPECT_GT(med_depth, 1.0);
    EXPECT_LT(med_depth, 6.0);
    EXPECT_GT(d10, 0.5);
    EXPECT_LT(d90, 15.0);
    if (!unc_pass.empty()) {
      EXPECT_LT(test::median(unc_pass), test::median(unc_fail));
    }
  }
}

TEST(StereoMatcher, DenseUncertaintyIsNormalized) {
  const auto frames = test::inflightFrames();
  DenseStereoMatcher m(DenseConfig{});
  const auto uv = detectLeft(frames[0].left);
  const StereoMatches r = m.match({frames[0].left, frames[0].right}, uv);
  ASSERT_EQ(r.uncertainty.size(), uv.size());
  for (size_t i = 0; i < uv.size(); ++i)
    if (r.valid[i]) {
      EXPECT_GE(r.uncertainty[i], 0.0);
      EXPECT_LE(r.uncertainty[i], 1.0);
    }
  double lo, hi;
  cv::minMaxLoc(m.lastSigmaHat(), &lo, &hi);
  EXPECT_NEAR(lo, 0.0, 1e-6);
  EXPECT_NEAR(hi, 1.0, 1e-3);
  EXPECT_EQ(m.lastFlow().type(), CV_32FC2);
  EXPECT_TRUE(m.match({frames[0].left, frames[0].right}, {}).uv_right.empty());
}

TEST(StereoMatcher, BlurredAndDarkenedPairsStillMatch) {
  const auto frames = test::inflightFrames();
  const StereoVerifier ver(VerifierConfig{}, test::eurocStereo());
  FrontendConfig cfg;
  cv::Mat bl, br, dl, dr;
  cv::GaussianBlur(frames[0].left, bl, cv::Size(0, 0), 2.0);
  cv::GaussianBlur(frames[0].right, br, cv::Size(0, 0), 2.0);
  frames[0].left.convertTo(dl, CV_8UC1, 0.3);
  frames[0].right.convertTo(dr, CV_8UC1, 0.3);
  for (const std::string name : {"klt", "dense"}) {
    auto m = makeStereoMatcher(name, cfg, test::eurocStereo());
    for (int which = 0; which < 2; ++which) {
      const cv::Mat& l = which ? dl : bl;
      const cv::Mat& r = which ? dr : br;
      const auto uv = detectLeft(l);
      const StereoMatches s = m->match({l, r}, uv);
      int acc = 0;
      for (size_t i = 0; i < uv.size(); ++i)
        acc += s.valid[i] && ver.verify(uv[i], s.uv_right[i], s.uncertainty.empty()
                                                                  ? -1.0
                                                                  : s.uncertainty[i]) ==
                                 MatchVerdict::kAccepted;
      std::printf("%-5s %s: %zu features, %d verified matches\n", name.c_str(),
                  which ? "dark" : "blur", uv.size(), acc);
      EXPECT_GT(acc, 100);
    }
  }
}

class FakeLearned final : public StereoMatcher {
 public:
  std::string name() const override { return "searaft"; }
  StereoSource source() const override { return StereoSource::kLearned; }
  bool hasUncertainty() const override { return true; }
  StereoMatches match(const StereoImages&, const std::vector<Vec2>& uv) override {
    return {uv, std::vector<double>(uv.size(), 0.2), std::vector<uint8_t>(uv.size(), 1)};
  }
};

TEST(MakeStereoMatcher, NamesAndTheMissingLearnedMatcher) {
  FrontendConfig cfg;
  const StereoCalibration& calib = test::eurocStereo();
  EXPECT_EQ(makeStereoMatcher("klt", cfg, calib)->source(), StereoSource::kKlt);
  EXPECT_EQ(makeStereoMatcher("dense", cfg, calib)->source(), StereoSource::kDense);
  try {
    makeStereoMatcher("searaft", cfg, calib);
    FAIL() << "searaft without a factory must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("SEA-RAFT matcher not built/weights not found"),
              std::string::npos);
  }
  EXPECT_THROW(makeStereoMatcher("sgbm", cfg, calib), std::invalid_argument);
  const LearnedMatcherFactory factory = [](const FrontendConfig&, const StereoCalibration&) {
    return std::make_unique<FakeLearned>();
  };
  EXPECT_EQ(makeStereoMatcher("searaft", cfg, calib, factory)->source(), StereoSource::kLearned);
  const LearnedMatcherFactory no_weights = [](const FrontendConfig&, const StereoCalibration&) {
    return std::unique_ptr<StereoMatcher>();
  };
  EXPECT_THROW(makeStereoMatcher("searaft", cfg, calib, no_weights), std::runtime_error);
}

}  // namespace
}  // namespace gvio
