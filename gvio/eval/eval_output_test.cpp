#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "gvio/eval/eval_json.hpp"
#include "gvio/eval/svg_plot.hpp"

namespace gvio {
namespace {

namespace fs = std::filesystem;

std::vector<StampedPose> circle(int n, double r) {
  std::vector<StampedPose> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    out.push_back(
        {i * 50000000LL, SE3(Quat::Identity(), Vec3(r * std::cos(a), r * std::sin(a), 0))});
  }
  return out;
}

std::string tmpPath(const std::string& name) {
  return (fs::temp_directory_path() / ("gvio_eval_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t countOf(const std::string& s, const std::string& needle) {
  size_t n = 0;
  for (size_t pos = s.find(needle); pos != std::string::npos; pos = s.find(needle, pos + 1)) ++n;
  return n;
}

TEST(EvalJson, HasTheContractKeys) {
  const auto gt = circle(100, 2.0);
  auto est = circle(100, 2.0);
  for (auto& p : est) p.T_w_b.translation() += Vec3(1, 2, 3);
  EvalOptions opt;
  opt.rpe_deltas_m = {1.0};
  const AteResult r = evaluateAte(gt, est, opt);
  const std::string path = tmpPath("eval.json");
  writeEvalJson(path, r, {{"est_file", "e.txt"}});
  const nlohmann::json j = nlohmann::json::parse(slurp(path));
  fs::remove(path);
  for (const char* k : {"ate_rmse_m", "ate_mean_m", "ate_median_m", "ate_max_m", "ate_std_m",
                        "matched", "align", "scale", "alignment", "rpe", "est_file"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["matched"].get<int>(), 100);
  EXPECT_EQ(j["align"].get<std::string>(), "se3");
  EXPECT_DOUBLE_EQ(j["scale"].get<double>(), 1.0);
  EXPECT_LT(j["ate_rmse_m"].get<double>(), 1e-9);
  EXPECT_NEAR(j["alignment"]["translation"][1].get<double>(), -2.0, 1e-9);
  EXPECT_EQ(j["alignment"]["matrix"].size(), 4u);
  EXPECT_EQ(j["rpe"][0]["delta_m"].get<double>(), 1.0);
  EXPECT_TRUE(j["rpe"][0].contains("trans_rmse_m"));
  EXPECT_TRUE(j["rpe"][0].contains("rot_rmse_deg"));
}

TEST(Svg, IsAWellFormedSelfContainedFigure) {
  const auto gt = circle(200, 3.0);
  auto est = circle(200, 3.1);
  const AteResult r = evaluateAte(gt, est);
  const std::string path = tmpPath("plot.svg");
  writeTrajectorySvg(path, r, "circle <test>");
  const std::string s = slurp(path);
  fs::remove(path);
  EXPECT_EQ(s.rfind("<?xml", 0), 0u);
  EXPECT_NE(s.find("</svg>"), std::string::npos);
  EXPECT_EQ(countOf(s, "<polyline"), 3u);  // gt, estimate, error curve
  for (const char* label : {"ground truth", "estimate (aligned)", "x [m]", "y [m]", "ATE [m]",
                            "time [s]", "RMSE", "circle &lt;test&gt;"}) {
    EXPECT_NE(s.find(label), std::string::npos) << label;
  }
  EXPECT_EQ(s.find("href"), std::string::npos);  // nothing external
  EXPECT_EQ(s.find("<script"), std::string::npos);
  EXPECT_EQ(countOf(s, "<text"), countOf(s, "</text>"));
}

TEST(Svg, NiceTicks) {
  const auto t = niceTicks(0.0, 1.0);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_NEAR(t[1], 0.2, 1e-12);
  EXPECT_NEAR(t.back(), 1.0, 1e-12);
  const auto u = niceTicks(-3.2, 7.9);
  EXPECT_NEAR(u[1] - u[0], 2.0, 1e-12);
  EXPECT_NEAR(u.front(), -2.0, 1e-12);
  EXPECT_NEAR(u.back(), 6.0, 1e-12);
}

TEST(Svg, UnwritablePathNamesTheFile) {
  const auto gt = circle(10, 1.0);
  const AteResult r = evaluateAte(gt, gt);
  try {
    writeTrajectorySvg("/nonexistent/dir/p.svg", r);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/p.svg"), std::string::npos);
  }
}

}  // namespace
}  // namespace gvio
