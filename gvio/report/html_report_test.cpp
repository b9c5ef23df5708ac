// report.html's data and assembly (docs/report.md) on run folders with known content. The
// page itself is checked in headless Chromium by web/test/report_test.mjs (ctest
// report.browser).
#include "gvio/report/html_report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "gvio/core/atomic_file.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/mapping/gaussian_ply.hpp"
#include "gvio/pipeline/report.hpp"

namespace gvio {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

fs::path tempDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("gvio_report_" + name + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

std::string decode64(const std::string& s) {
  const std::string k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  int val = 0, bits = -8;
  for (char c : s) {
    if (c == '=') break;
    val = (val << 6) + int(k.find(c));
    bits += 6;
    if (bits >= 0) {
      out.push_back(char((val >> bits) & 0xFF));
      bits -= 8;
    }
  }
  return out;
}

TEST(HtmlReport, Base64MatchesTheRfc4648Vectors) {
  EXPECT_EQ(base64Encode(""), "");
  EXPECT_EQ(base64Encode("f"), "Zg==");
  EXPECT_EQ(base64Encode("fo"), "Zm8=");
  EXPECT_EQ(base64Encode("foo"), "Zm9v");
  EXPECT_EQ(base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64Encode("foobar"), "Zm9vYmFy");
  std::string all;
  for (int i = 0; i < 256; ++i) all.push_back(char(i));
  EXPECT_EQ(decode64(base64Encode(all)), all);
}

TEST(HtmlReport, SplatEncodingIsTheAntimatter15Layout) {
  Gaussian g;
  g.mean = Vec3(1.5, -2.0, 0.25);
  g.scale = Vec3(0.01, 0.02, 0.03);
  g.rotation = Quat(Eigen::AngleAxisd(0.7, Vec3(0, 0, 1)));
  g.f_dc = {shDcFromIntensity(0.8), shDcFromIntensity(0.2), shDcFromIntensity(0.5)};
  g.opacity = 0.6;
  const std::string b = encodeSplats({g, g});
  ASSERT_EQ(b.size(), 64u);
  float f[6];
  std::memcpy(f, b.data(), sizeof(f));
  EXPECT_FLOAT_EQ(f[0], 1.5f);
  EXPECT_FLOAT_EQ(f[1], -2.0f);
  EXPECT_FLOAT_EQ(f[2], 0.25f);
  EXPECT_FLOAT_EQ(f[3], 0.01f);
  EXPECT_FLOAT_EQ(f[5], 0.03f);
  const auto u = [&](int i) { return int(uint8_t(b[24 + i])); };
  // Colour = 0.5 + C0 f_dc = the intensity the SH DC coefficient encodes.
  EXPECT_NEAR(u(0), 0.8 * 255, 1.0);
  EXPECT_NEAR(u(1), 0.2 * 255, 1.0);
  EXPECT_NEAR(u(2), 0.5 * 255, 1.0);
  EXPECT_NEAR(u(3), 0.6 * 255, 1.0);
  // Rotation w x y z as q * 128 + 128.
  EXPECT_NEAR(u(4), std::cos(0.35) * 128 + 128, 1.0);
  EXPECT_EQ(u(5), 128);
  EXPECT_EQ(u(6), 128);
  EXPECT_NEAR(u(7), std::sin(0.35) * 128 + 128, 1.0);
}

// A run folder whose estimate is the ground truth seen from another world frame (a known
// rigid transform), with frames.csv, landmarks.ply and a map.
struct FakeRun {
  fs::path dir;
  SE3 T_est_gt;  // ground-truth frame -> estimator frame
  std::vector<StampedPose> gt;
};

FakeRun makeRun(const std::string& name) {
  FakeRun f;
  f.dir = tempDir(name);
  f.T_est_gt = SE3(Quat(Eigen::AngleAxisd(1.1, Vec3(0.2, -0.3, 1).normalized())), Vec3(3, -1, 0.5));
  std::vector<StampedPose> est;
  for (int i = 0; i < 50; ++i) {
    const double s = 0.1 * i;
    const SE3 T(Quat(Eigen::AngleAxisd(0.3 * s, Vec3::UnitZ())),
                Vec3(std::cos(s), std::sin(s), 0.1 * s));
    f.gt.push_back({TimeNs(1000000000000LL + i * 50000000LL), T});
    est.push_back({f.gt.back().t, f.T_est_gt * T});
  }
  writeTumTrajectory((f.dir / "gt.txt").string(), f.gt, {});
  writeTumTrajectory((f.dir / "trajectory.txt").string(), est, {});
  std::vector<FrameRecord> frames(52);
  for (size_t i = 0; i < frames.size(); ++i) {
    frames[i].t = 1000000000000LL + (TimeNs(i) - 2) * 50000000LL;
    frames[i].has_pose = i >= 2;
    frames[i].first_pose = i == 2;
    frames[i].restart = i == 30;
    frames[i].frontend.features = 100 + int(i);
    frames[i].frontend.stereo.rejected_epipolar = 3;
    frames[i].backend_ms = 1.25;
  }
  put(f.dir / "frames.csv", framesCsv(frames));
  std::unordered_map<int64_t, Vec3> lms = {{7, f.T_est_gt * Vec3(1, 2, 3)},
                                           {3, f.T_est_gt * Vec3(-1, 0, 2)}};
  writeLandmarksPly((f.dir / "landmarks.ply").string(), lms);
  std::vector<Gaussian> map(10);
  for (size_t i = 0; i < map.size(); ++i) {
    map[i].mean = f.T_est_gt * Vec3(double(i), 0, 1);
    map[i].scale = Vec3(0.01, 0.02, 0.04);
  }
  writeGaussianPly((f.dir / "map.ply").string(), map);
  json report = {{"dataset", "/data/fake_seq"},
                 {"ground_truth", (f.dir / "gt.txt").string()},
                 {"eval", {{"align", "se3"}, {"max_dt_s", 0.01}}},
                 {"failure_reasons", {"estimator lost <odd> & \"quoted\""}},
                 {"initialization", {{"method", "standstill"}}},
                 {"frames", {{"processed", 52}, {"with_pose", 50}}},
                 {"timing_ms", {{"frontend.total", {{"mean_ms", 5.0}, {"count", 52}}}}},
                 {"note", "a </script> and <!-- inside a string"}};
  put(f.dir / "report.json", report.dump(2));
  put(f.dir / "config.yaml", "frontend:\n  detector: fast\n");
  return f;
}

TEST(HtmlReport, RunDataIsAlignedToTheGroundTruthWithEveryPart) {
  const FakeRun f = makeRun("data");
  HtmlReportOptions opt;
  opt.max_splats = 4;
  opt.max_ellipsoids = 2;
  const json d = runReportData(f.dir.string(), opt);
  EXPECT_EQ(d["kind"], "run");
  EXPECT_EQ(d["title"], "fake_seq");
  ASSERT_TRUE(d["aligned"].get<bool>());
  // Positions in the ground truth's frame: the estimate equals the truth after alignment.
  ASSERT_EQ(d["trajectory"]["x"].size(), 50u);
  for (size_t i = 0; i < 50; ++i) {
    const Vec3 p(d["trajectory"]["x"][i], d["trajectory"]["y"][i], d["trajectory"]["z"][i]);
    EXPECT_LT((p - f.gt[i].T_w_b.translation()).norm(), 1e-6) << i;
  }
  // Times from the first processed frame (two frames before the first pose).
  EXPECT_NEAR(d["trajectory"]["t"][0].get<double>(), 0.1, 1e-6);
  EXPECT_NEAR(d["frames"]["t"][0].get<double>(), 0.0, 1e-9);
  ASSERT_TRUE(d["errors"].is_object());
  for (const auto& e : d["errors"]["trans_m"]) EXPECT_LT(e.get<double>(), 1e-6);
  for (const auto& e : d["errors"]["rot_deg"]) EXPECT_LT(e.get<double>(), 1e-4);
  EXPECT_EQ(d["ground_truth"]["x"].size(), 50u);
  ASSERT_TRUE(d["rpe"].is_array());
  EXPECT_EQ(d["rpe"][0]["delta_m"], 1.0);
  // Per-frame columns under the documented names.
  EXPECT_EQ(d["frames"]["features"][5], 105);
  EXPECT_EQ(d["frames"]["status"][1], 0);
  EXPECT_EQ(d["frames"]["status"][2], 1);
  EXPECT_EQ(d["frames"]["rej_epipolar"][0], 3);
  EXPECT_DOUBLE_EQ(d["frames"]["backend_ms"][7].get<double>(), 1.25);
  // Events: the initialization and the restart, with the reason report.json gives.
  ASSERT_EQ(d["events"].size(), 2u);
  EXPECT_EQ(d["events"][0]["kind"], "init");
  EXPECT_EQ(d["events"][0]["label"], "initialized (standstill)");
  EXPECT_NEAR(d["events"][0]["t"].get<double>(), 0.1, 1e-6);
  EXPECT_EQ(d["events"][1]["kind"], "restart");
  EXPECT_EQ(d["events"][1]["label"], "estimator lost <odd> & \"quoted\"");
  EXPECT_EQ(d["timers"][0]["name"], "frontend.total");
  EXPECT_EQ(d["config"], "frontend:\n  detector: fast\n");
  // Landmarks (sorted by id) and the map moved into the ground truth's frame too.
  ASSERT_EQ(d["landmarks"]["x"].size(), 2u);
  EXPECT_NEAR(d["landmarks"]["x"][0].get<double>(), -1.0, 1e-5);  // id 3
  EXPECT_NEAR(d["landmarks"]["z"][1].get<double>(), 3.0, 1e-5);   // id 7
  EXPECT_EQ(d["map"]["count"], 4);
  EXPECT_EQ(d["map"]["total"], 10);
  const std::string splats = decode64(d["map"]["base64"].get<std::string>());
  ASSERT_EQ(splats.size(), 4u * 32u);
  float p[3];
  std::memcpy(p, splats.data() + 32 * 2, sizeof(p));  // the 3rd of 4 of 10: Gaussian 5
  EXPECT_NEAR(p[0], 5.0, 1e-4);
  EXPECT_NEAR(p[1], 0.0, 1e-4);
  EXPECT_NEAR(p[2], 1.0, 1e-4);
  ASSERT_EQ(d["ellipsoids"].size(), 2u);
  EXPECT_NEAR(d["ellipsoids"][0]["s"][2].get<double>(), 0.12, 1e-6);  // 3 sigma (float PLY)
  fs::remove_all(f.dir);
}

TEST(HtmlReport, WithoutGroundTruthTheEstimateStaysInItsFrame) {
  FakeRun f = makeRun("nogt");
  fs::remove(f.dir / "gt.txt");
  fs::remove(f.dir / "frames.csv");
  fs::remove(f.dir / "map.ply");
  const json d = runReportData(f.dir.string(), HtmlReportOptions{});
  EXPECT_FALSE(d["aligned"].get<bool>());
  EXPECT_TRUE(d["ground_truth"].is_null());
  EXPECT_TRUE(d["errors"].is_null());
  EXPECT_TRUE(d["frames"].is_null());
  EXPECT_TRUE(d["map"].is_null());
  EXPECT_TRUE(d["events"].empty());
  const Vec3 p0 = f.T_est_gt * f.gt[0].T_w_b.translation();
  EXPECT_NEAR(d["trajectory"]["x"][0].get<double>(), p0.x(), 1e-6);
  EXPECT_NEAR(d["trajectory"]["t"][0].get<double>(), 0.0, 1e-9);
  fs::remove_all(f.dir);
}

TEST(HtmlReport, BadFilesAreNamed) {
  const FakeRun f = makeRun("bad");
  put(f.dir / "frames.csv", "t_s,pose\n1.0,1\n2.0,abc\n");
  try {
    runReportData(f.dir.string(), HtmlReportOptions{});
    FAIL() << "a garbled frames.csv was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("frames.csv: line 3, column 'pose'"), std::string::npos)
        << e.what();
  }
  put(f.dir / "frames.csv", "t_s,pose\n");
  put(f.dir / "landmarks.ply",
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n12345678");
  try {
    runReportData(f.dir.string(), HtmlReportOptions{});
    FAIL() << "a truncated landmarks.ply was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("landmarks.ply: the header promises 1000"),
              std::string::npos)
        << e.what();
  }
  put(f.dir / "report.json", "{\"dataset\": ");
  EXPECT_THROW(runReportData(f.dir.string(), HtmlReportOptions{}), std::runtime_error);
  fs::remove(f.dir / "report.json");
  try {
    runReportData(f.dir.string(), HtmlReportOptions{});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a gvio run folder"), std::string::npos) << e.what();
  }
  fs::remove_all(f.dir);
}

// A stand-in web/ whose files hold the sequences that would end a <script> early.
fs::path fakeWeb(const std::string& name) {
  const fs::path w = tempDir(name);
  for (const char* p :
       {"node_modules/hammerjs/hammer.min.js", "node_modules/chart.js/dist/chart.umd.js",
        "node_modules/chartjs-plugin-zoom/dist/chartjs-plugin-zoom.min.js",
        "node_modules/three/build/three.module.min.js",
        "node_modules/three/examples/jsm/controls/OrbitControls.js",
        "node_modules/@mkkellogg/gaussian-splats-3d/build/gaussian-splats-3d.module.js",
        "report/view3d.js", "report/report.js"})
    put(w / p, std::string("var s = '</SCRIPT>' + \"<!-- x\"; // ") + p + "\n");
  put(w / "report/report.css", "body { margin: 0 }\n");
  return w;
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t i = 0; (i = s.find(what, i)) != std::string::npos; i += what.size()) ++n;
  return n;
}

TEST(HtmlReport, PageInlinesEverythingAndNothingEndsAScriptEarly) {
  const FakeRun f = makeRun("page");
  HtmlReportOptions opt;
  opt.web_dir = fakeWeb("web").string();
  const std::string path = writeRunHtmlReport(f.dir.string(), opt);
  EXPECT_EQ(path, (f.dir / "report.html").string());
  std::ifstream in(path);
  const std::string html((std::istreambuf_iterator<char>(in)), {});
  // 1 data + 3 libraries + 4 modules + report.js: every "</script" is a real end tag.
  std::string lower = html;
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  EXPECT_EQ(count(lower, "<script"), 9u);
  EXPECT_EQ(count(lower, "</script"), 9u);
  EXPECT_EQ(count(html, "<!--"), 0u);
  EXPECT_NE(html.find("<\\/SCRIPT>"), std::string::npos);
  EXPECT_NE(html.find("id=\"gvio-lib-splats\""), std::string::npos);
  EXPECT_NE(html.find("<title>gvio report: fake_seq</title>"), std::string::npos);
  // The data block parses back to runReportData's object.
  const std::string open = "<script type=\"application/json\" id=\"gvio-data\">";
  const size_t a = html.find(open) + open.size();
  const json back = json::parse(html.substr(a, html.find("</script>", a) - a));
  EXPECT_EQ(back, runReportData(f.dir.string(), opt));
  EXPECT_EQ(back["report"]["note"], "a </script> and <!-- inside a string");
  fs::remove_all(f.dir);
  fs::remove_all(opt.web_dir);
}

TEST(HtmlReport, MissingLibrariesNameTheFileAndTheFix) {
  const FakeRun f = makeRun("missing");
  HtmlReportOptions opt;
  opt.web_dir = fakeWeb("web_missing").string();
  fs::remove(fs::path(opt.web_dir) / "node_modules/chart.js/dist/chart.umd.js");
  try {
    writeRunHtmlReport(f.dir.string(), opt);
    FAIL() << "no error without Chart.js";
  } catch (const MissingWebAssets& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("chart.umd.js is missing"), std::string::npos) << m;
    EXPECT_NE(m.find("scripts/setup.sh"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(f.dir / "report.html"));
  fs::remove_all(f.dir);
  fs::remove_all(opt.web_dir);
}

TEST(HtmlReport, ARunWithoutPosesStillHasAPage) {
  // A run that never initialised writes trajectory.txt with its header only: the page shows
  // the rest (the report, the frame log) and an empty path, instead of failing.
  FakeRun f = makeRun("noposes");
  put(f.dir / "trajectory.txt", "# timestamp tx ty tz qx qy qz qw\n");
  const json d = runReportData(f.dir.string(), HtmlReportOptions{});
  EXPECT_FALSE(d["aligned"].get<bool>());
  EXPECT_TRUE(d["trajectory"]["x"].empty());
  EXPECT_FALSE(d["frames"].is_null());
  HtmlReportOptions opt;
  opt.web_dir = fakeWeb("web_noposes").string();
  EXPECT_NE(renderHtmlReport(d, opt).find("gvio-data"), std::string::npos);
  fs::remove_all(opt.web_dir);
  fs::remove_all(f.dir);
}

TEST(HtmlReport, BenchDataReadsRunsAndTables) {
  const fs::path d = tempDir("bench");
  put(d / "runs.csv",
      "dataset,config,run,success,ate_rmse_m,frames,with_pose,failures,fps,wall_s\n"
      "room,default,0,1,0.0123,100,98,0,20.5,4.9\n"
      "room,s-klt,0,0,nan,100,12,3,19.0,5.2\n");
  put(d / "table.md", "| config | room |\n|---|---|\n| default | 0.0123 |\n");
  const json b = benchReportData(d.string());
  EXPECT_EQ(b["kind"], "bench");
  ASSERT_EQ(b["bench"]["runs"].size(), 2u);
  EXPECT_EQ(b["bench"]["runs"][0]["dataset"], "room");
  EXPECT_TRUE(b["bench"]["runs"][0]["success"].get<bool>());
  EXPECT_DOUBLE_EQ(b["bench"]["runs"][0]["ate_rmse_m"].get<double>(), 0.0123);
  EXPECT_FALSE(b["bench"]["runs"][1]["success"].get<bool>());
  EXPECT_TRUE(b["bench"]["runs"][1]["ate_rmse_m"].is_null());
  EXPECT_EQ(b["bench"]["runs"][1]["failures"], 3);
  EXPECT_TRUE(b["bench"]["timing_md"].is_null());
  EXPECT_NE(b["bench"]["table_md"].get<std::string>().find("| default | 0.0123 |"),
            std::string::npos);
  fs::remove(d / "runs.csv");
  EXPECT_THROW(benchReportData(d.string()), std::runtime_error);
  fs::remove_all(d);
}

}  // namespace
}  // namespace gvio
