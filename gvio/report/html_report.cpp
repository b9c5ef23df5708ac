#include "gvio/report/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "gvio/core/atomic_file.hpp"
#include "gvio/eval/ate.hpp"
#include "gvio/eval/svg_plot.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/mapping/gaussian_ply.hpp"

namespace gvio {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Evenly spread indices: all of 0..n-1 when n <= cap, else cap of them.
std::vector<size_t> spread(size_t n, size_t cap) {
  std::vector<size_t> idx;
  const size_t m = std::min(n, cap);
  idx.reserve(m);
  for (size_t i = 0; i < m; ++i) idx.push_back(n <= cap ? i : size_t(double(i) * n / m));
  return idx;
}

json xyzSeries(const std::vector<StampedPose>& poses, const std::vector<size_t>& idx, TimeNs t0,
               const Sim3Transform& T) {
  json t = json::array(), x = json::array(), y = json::array(), z = json::array();
  for (size_t i : idx) {
    const Vec3 p = T.apply(Vec3(poses[i].T_w_b.translation()));
    t.push_back(nsToSec(poses[i].t - t0));
    x.push_back(p.x());
    y.push_back(p.y());
    z.push_back(p.z());
  }
  return {{"t", t}, {"x", x}, {"y", y}, {"z", z}};
}

// frames.csv (gvio/pipeline/report.hpp) into column arrays named as docs/report.md says.
json framesData(const std::string& path, TimeNs* t0) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return nullptr;
  std::vector<std::string> cols;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) cols.push_back(line);
  static const std::map<std::string, std::string> rename = {{"t_s", "t"},
                                                            {"pose", "status"},
                                                            {"stereo_checked", "checked"},
                                                            {"stereo_accepted", "accepted"},
                                                            {"rej_invalid", "invalid"}};
  json out = json::object();
  std::vector<std::string> names;
  for (const std::string& c : cols) {
    names.push_back(rename.count(c) ? rename.at(c) : c);
    out[names.back()] = json::array();
  }
  double first = -1.0;
  for (int row = 2; std::getline(in, line); ++row) {
    std::stringstream ss(line);
    std::string cell;
    for (size_t c = 0; c < names.size(); ++c) {
      if (!std::getline(ss, cell, ','))
        throw std::runtime_error(path + ": line " + std::to_string(row) + " has " +
                                 std::to_string(c) + " of " + std::to_string(names.size()) +
                                 " columns");
      double v = 0.0;
      try {
        v = std::stod(cell);
      } catch (const std::exception&) {
        throw std::runtime_error(path + ": line " + std::to_string(row) + ", column '" + cols[c] +
                                 "': not a number: '" + cell + "'");
      }
      if (c == 0) {
        if (first < 0) first = v;
        v -= first;
      }
      out[names[c]].push_back(v);
    }
  }
  if (first >= 0 && *t0 < 0) *t0 = TimeNs(std::llround(first * 1e9));
  return out;
}

json eventsFrom(const json& frames, const json& report) {
  json ev = json::array();
  if (frames.is_null() || !frames.contains("first_pose")) return ev;
  std::vector<std::string> reasons;
  if (report.contains("failure_reasons"))
    for (const auto& r : report["failure_reasons"]) reasons.push_back(r.get<std::string>());
  size_t restarts = 0;
  for (size_t i = 0; i < frames["t"].size(); ++i) {
    const double t = frames["t"][i].get<double>();
    if (frames["first_pose"][i].get<double>() > 0) {
      const std::string how = report.contains("initialization")
                                  ? report["initialization"].value("method", std::string())
                                  : std::string();
      ev.push_back({{"t", t},
                    {"kind", "init"},
                    {"label", "initialized" + (how.empty() ? "" : " (" + how + ")")}});
    }
    if (frames["restart"][i].get<double>() > 0) {
      const std::string why = restarts < reasons.size() ? reasons[restarts] : "restart";
      ++restarts;
      ev.push_back({{"t", t}, {"kind", "restart"}, {"label", why}});
    }
  }
  return ev;
}

json timersFrom(const json& report) {
  json out = json::array();
  if (!report.contains("timing_ms")) return out;
  for (const auto& [name, v] : report["timing_ms"].items())
    out.push_back({{"name", name},
                   {"mean_ms", v.value("mean_ms", 0.0)},
                   {"std_ms", v.value("std_ms", 0.0)},
                   {"max_ms", v.value("max_ms", 0.0)},
                   {"count", v.value("count", 0)},
                   {"total_ms", v.value("total_ms", 0.0)}});
  return out;
}

double angleDeg(const SE3& a, const SE3& b) {
  const Quat q = Quat(a.rotation()).conjugate() * Quat(b.rotation());
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * 180.0 / M_PI;
}

// The ground truth, the alignment and the per-pose errors, when the run had a ground truth
// that can still be read and evaluated the way `gvio run` did (report.json's eval.align).
struct GtPart {
  bool ok = false;
  Sim3Transform T;
  json gt = nullptr, errors = nullptr, rpe = nullptr;
};

GtPart groundTruthPart(const json& report, const std::vector<StampedPose>& est, TimeNs t0,
                       const HtmlReportOptions& opt) {
  GtPart g;
  const std::string path = report.value("ground_truth", std::string());
  if (path.empty() || est.size() < 3 || !fs::exists(path)) return g;
  EvalOptions eo;
  eo.rpe_deltas_m = {1.0, 5.0};
  if (report.contains("eval")) {
    eo.align = parseAlignment(report["eval"].value("align", std::string("se3")));
    eo.max_dt_s = report["eval"].value("max_dt_s", eo.max_dt_s);
  }
  AteResult ate;
  std::vector<StampedPose> gt;
  try {
    gt = readTrajectory(path);
    ate = evaluateAte(gt, est, eo);
  } catch (const std::exception&) {
    return g;  // report.json has the evaluation error; the page shows no ground truth
  }
  g.ok = true;
  g.T = ate.T_gt_est;
  std::vector<StampedPose> span;
  for (const auto& p : gt)
    if (p.t >= est.front().t && p.t <= est.back().t) span.push_back(p);
  g.gt = xyzSeries(span, spread(span.size(), opt.max_gt_points), t0, Sim3Transform{});
  json t = json::array(), e = json::array(), r = json::array();
  for (size_t i = 0; i < ate.t.size(); ++i) {
    t.push_back(nsToSec(ate.t[i] - t0));
    e.push_back(ate.errors_m[i]);
    r.push_back(angleDeg(ate.gt_matched[i].T_w_b, ate.est_aligned[i].T_w_b));
  }
  g.errors = {{"t", t}, {"trans_m", e}, {"rot_deg", r}};
  g.rpe = json::array();
  for (const RpeResult& x : ate.rpe)
    g.rpe.push_back({{"delta_m", x.delta_m},
                     {"pairs", x.trans_m.count},
                     {"trans_rmse_m", x.trans_m.rmse},
                     {"trans_mean_m", x.trans_m.mean},
                     {"rot_rmse_deg", x.rot_deg.rmse}});
  return g;
}

// Binary little-endian PLY with float x y z first (landmarks.ply as the pipeline writes it).
std::vector<Vec3> readPointsPly(const std::string& path) {
  const std::string bytes = readFile(path);
  const size_t end = bytes.find("end_header\n");
  const size_t nv = bytes.find("element vertex ");
  if (end == std::string::npos || nv == std::string::npos || bytes.rfind("ply\n", 0) != 0)
    throw std::runtime_error(path + ": not a PLY file written by gvio (no header)");
  const long n = std::atol(bytes.c_str() + nv + 15);
  const size_t body = end + 11;
  if (n < 0 || bytes.size() - body < size_t(n) * 12)
    throw std::runtime_error(path + ": the header promises " + std::to_string(n) +
                             " vertices, the file holds " +
                             std::to_string((bytes.size() - body) / 12));
  std::vector<Vec3> pts(n);
  for (long i = 0; i < n; ++i) {
    float v[3];
    std::memcpy(v, bytes.data() + body + 12 * i, sizeof(v));
    pts[i] = Vec3(v[0], v[1], v[2]);
  }
  return pts;
}

json landmarksData(const std::string& path, const Sim3Transform& T, const HtmlReportOptions& opt) {
  if (!fs::exists(path)) return nullptr;
  const std::vector<Vec3> pts = readPointsPly(path);
  json x = json::array(), y = json::array(), z = json::array();
  for (size_t i : spread(pts.size(), opt.max_landmarks)) {
    const Vec3 p = T.apply(pts[i]);
    x.push_back(p.x());
    y.push_back(p.y());
    z.push_back(p.z());
  }
  return {{"x", x}, {"y", y}, {"z", z}, {"total", pts.size()}};
}

// The map subsampled and moved into the trajectory's frame: splats and ellipsoids.
void mapData(const std::string& path, const Sim3Transform& T, const HtmlReportOptions& opt,
             json* map, json* ellipsoids) {
  *map = nullptr;
  *ellipsoids = json::array();
  if (!fs::exists(path)) return;
  const std::vector<Gaussian> all = readGaussianPly(path);
  std::vector<Gaussian> view;
  for (size_t i : spread(all.size(), opt.max_splats)) {
    Gaussian g = all[i];
    g.mean = T.apply(g.mean);
    g.rotation = (Quat(T.R) * g.rotation).normalized();
    g.scale *= T.scale;
    view.push_back(g);
  }
  *map = {{"format", "splat"},
          {"count", view.size()},
          {"total", all.size()},
          {"base64", base64Encode(encodeSplats(view))}};
  for (size_t i : spread(view.size(), opt.max_ellipsoids)) {
    const Gaussian& g = view[i];
    const Vec3 s = 3.0 * g.scale;
    ellipsoids->push_back({{"c", {g.mean.x(), g.mean.y(), g.mean.z()}},
                           {"q", {g.rotation.w(), g.rotation.x(), g.rotation.y(), g.rotation.z()}},
                           {"s", {s.x(), s.y(), s.z()}}});
  }
}

// Inlined page code and libraries (docs/report.md): the element type and the file under web/.
struct Asset {
  const char* id;    // "" for a classic script
  const char* path;  // relative to web/
};
const Asset kClassicLibs[] = {
    {"", "node_modules/hammerjs/hammer.min.js"},
    {"", "node_modules/chart.js/dist/chart.umd.js"},
    {"", "node_modules/chartjs-plugin-zoom/dist/chartjs-plugin-zoom.min.js"}};
const Asset kModules[] = {
    {"gvio-lib-three", "node_modules/three/build/three.module.min.js"},
    {"gvio-lib-orbit", "node_modules/three/examples/jsm/controls/OrbitControls.js"},
    {"gvio-lib-splats",
     "node_modules/@mkkellogg/gaussian-splats-3d/build/gaussian-splats-3d.module.js"},
    {"gvio-view3d", "report/view3d.js"}};

std::string asset(const HtmlReportOptions& opt, const char* rel) {
  const fs::path p = fs::path(opt.web_dir) / rel;
  if (!fs::exists(p))
    throw MissingWebAssets(
        "report.html: " + p.string() +
        " is missing (the report's libraries come from npm: run "
        "scripts/setup.sh, or `npm ci` in web/; GVIO_WEB_DIR names another web/)");
  return readFile(p);
}

// Script text safe inside <script>: no "</script" and no "<!--" (both equivalent in JS).
std::string scriptSafe(std::string s) {
  for (size_t i = 0; (i = s.find('<', i)) != std::string::npos; ++i) {
    if (s.compare(i + 1, 3, "!--") == 0) {
      s.insert(i + 1, "\\");
    } else if (i + 8 <= s.size() && s[i + 1] == '/') {
      std::string w = s.substr(i + 2, 6);
      std::transform(w.begin(), w.end(), w.begin(), ::tolower);
      if (w == "script") s.insert(i + 1, "\\");
    }
  }
  return s;
}

// JSON safe inside <script>: every '<' (only ever inside strings) as \u003c.
std::string jsonSafe(const json& j) {
  const std::string raw = j.dump();
  std::string out;
  out.reserve(raw.size() + 64);
  for (char c : raw) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}


}  // namespace

std::string base64Encode(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += k[(v >> s) & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint8_t(in[i]) << 16;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += k[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string encodeSplats(const std::vector<Gaussian>& gaussians) {
  constexpr double kC0 = 0.28209479177387814;
  const auto u8 = [](double v) { return uint8_t(std::clamp(std::lround(v), 0L, 255L)); };
  std::string out(gaussians.size() * 32, '\0');
  char* p = out.data();
  for (const Gaussian& g : gaussians) {
    const float f[6] = {float(g.mean.x()),  float(g.mean.y()),  float(g.mean.z()),
                        float(g.scale.x()), float(g.scale.y()), float(g.scale.z())};
    std::memcpy(p, f, sizeof(f));
    uint8_t b[8];
    for (int c = 0; c < 3; ++c) b[c] = u8(255.0 * (0.5 + kC0 * g.f_dc[c]));
    b[3] = u8(255.0 * g.opacity);
    const Quat q = g.rotation.normalized();
    const double w[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int c = 0; c < 4; ++c) b[4 + c] = u8(w[c] * 128.0 + 128.0);
    std::memcpy(p + 24, b, sizeof(b));
    p += 32;
  }
  return out;
}

namespace {
// Whether a text file has a line that is neither empty nor a '#' comment.
bool hasDataRows(const fs::path& p) {
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    const auto b = line.find_first_not_of(" \t\r");
    if (b != std::string::npos && line[b] != '#') return true;
  }
  return false;
}
}  // namespace

json runReportData(const std::string& run_dir, const HtmlReportOptions& opt) {
  const fs::path dir(run_dir);
  const fs::path report_path = dir / "report.json";
  if (!fs::exists(report_path))
    throw std::runtime_error(report_path.string() + ": not found (not a gvio run folder)");
  json report;
  try {
    report = json::parse(readFile(report_path));
  } catch (const json::exception& e) {
    throw std::runtime_error(report_path.string() + ": not valid JSON: " + e.what());
  }
  json d = {{"kind", "run"},
            {"title", fs::path(report.value("dataset", run_dir)).filename().string()},
            {"generator", "gvio " GVIO_VERSION},
            {"report", report}};
  TimeNs t0 = -1;
  d["frames"] = fs::exists(dir / "frames.csv") ? framesData((dir / "frames.csv").string(), &t0)
                                               : json(nullptr);
  std::vector<StampedPose> est;
  // A run that produced no pose writes a trajectory with only its header: the page then shows
  // the frame log and the report without a path (that is when it is needed most).
  if (fs::exists(dir / "trajectory.txt") && hasDataRows(dir / "trajectory.txt"))
    est = readTrajectory((dir / "trajectory.txt").string());
  if (t0 < 0 && !est.empty()) t0 = est.front().t;
  const GtPart g = groundTruthPart(report, est, t0, opt);
  d["aligned"] = g.ok;
  d["trajectory"] = xyzSeries(est, spread(est.size(), est.size()), t0, g.T);
  d["ground_truth"] = g.gt;
  d["errors"] = g.errors;
  d["rpe"] = g.rpe;
  d["events"] = eventsFrom(d["frames"], report);
  d["timers"] = timersFrom(report);
  d["config"] =
      fs::exists(dir / "config.yaml") ? json(readFile(dir / "config.yaml")) : json(nullptr);
  d["landmarks"] = landmarksData((dir / "landmarks.ply").string(), g.T, opt);
  json map, ellipsoids;
  mapData((dir / "map.ply").string(), g.T, opt, &map, &ellipsoids);
  d["map"] = map;
  d["ellipsoids"] = ellipsoids;
  return d;
}

json benchReportData(const std::string& bench_dir) {
  const fs::path dir(bench_dir);
  const fs::path csv = dir / "runs.csv";
  std::ifstream in(csv);
  std::string line;
  if (!in || !std::getline(in, line))
    throw std::runtime_error(csv.string() + ": not found or empty (not a gvio bench folder)");
  std::vector<std::string> cols;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) cols.push_back(line);
  json runs = json::array();
  for (int row = 2; std::getline(in, line); ++row) {
    std::stringstream ss(line);
    std::string cell;
    json r = json::object();
    for (const std::string& c : cols) {
      if (!std::getline(ss, cell, ','))
        throw std::runtime_error(csv.string() + ": line " + std::to_string(row) + " lacks '" + c +
                                 "'");
      if (c == "dataset" || c == "config" || c == "state") {
        r[c] = cell;
        continue;
      }
      char* endp = nullptr;
      const double v = std::strtod(cell.c_str(), &endp);
      const bool number = !cell.empty() && endp && *endp == '\0' && std::isfinite(v);
      r[c] = number ? json(v) : json(nullptr);
    }
    if (r.contains("success") && r["success"].is_number())
      r["success"] = r["success"].get<double>() > 0;
    runs.push_back(r);
  }
  const auto text = [&](const char* name) {
    return fs::exists(dir / name) ? json(readFile(dir / name)) : json(nullptr);
  };
  return {{"kind", "bench"},
          {"title", fs::absolute(dir).lexically_normal().filename().string()},
          {"generator", "gvio " GVIO_VERSION},
          {"bench",
           {{"runs", runs}, {"table_md", text("table.md")}, {"timing_md", text("timing.md")}}}};
}

std::string renderHtmlReport(const json& data, const HtmlReportOptions& opt) {
  std::string h =
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>gvio report: " +
      xmlEscape(data.value("title", std::string("run"))) + "</title>\n<style>\n" +
      asset(opt, "report/report.css") +
      "\n</style>\n</head>\n<body>\n"
      "<div id=\"gvio-app\"></div>\n<script type=\"application/json\" id=\"gvio-data\">" +
      jsonSafe(data) + "</script>\n";
  for (const Asset& a : kClassicLibs)
    h += "<script>\n" + scriptSafe(asset(opt, a.path)) + "\n</script>\n";
  for (const Asset& a : kModules)
    h += std::string("<script type=\"text/plain\" id=\"") + a.id + "\">\n" +
         scriptSafe(asset(opt, a.path)) + "\n</script>\n";
  h += "<script>\n" + scriptSafe(asset(opt, "report/report.js")) + "\n</script>\n</body></html>\n";
  return h;
}

std::string writeRunHtmlReport(const std::string& run_dir, const HtmlReportOptions& opt) {
  const std::string html = renderHtmlReport(runReportData(run_dir, opt), opt);
  const std::string path = (fs::path(run_dir) / "report.html").string();
  writeFileAtomic(path, html);
  return path;
}

std::string writeBenchHtmlReport(const std::string& bench_dir, const HtmlReportOptions& opt) {
  const std::string html = renderHtmlReport(benchReportData(bench_dir), opt);
  const std::string path = (fs::path(bench_dir) / "report.html").string();
  writeFileAtomic(path, html);
  return path;
}

}  // namespace gvio
