#include "gvio/io/trajectory_io.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "gvio/core/atomic_file.hpp"
#include "gvio/io/text_util.hpp"

namespace gvio {

namespace {

using text::where;

std::ifstream openOrThrow(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open trajectory file");
  return in;
}

// Parses fields [first, first+n) as finite doubles.
void parseFinite(const std::vector<std::string>& f, size_t first, size_t n, double* out,
                 const std::string& path, size_t line) {
  for (size_t k = 0; k < n; ++k) {
    const std::string& s = f[first + k];
    if (!text::parseDouble(s, &out[k])) {
      throw std::runtime_error(where(path, line) + "field " + std::to_string(first + k + 1) + " '" +
                               s + "' is not a number");
    }
    if (!std::isfinite(out[k])) {
      throw std::runtime_error(where(path, line) + "field " + std::to_string(first + k + 1) +
                               " is not finite ('" + s + "')");
    }
  }
}

Quat checkedQuat(double w, double x, double y, double z, const std::string& path, size_t line) {
  Quat q(w, x, y, z);
  if (q.norm() < 1e-6) throw std::runtime_error(where(path, line) + "quaternion has zero norm");
  q.normalize();
  return q;
}

}  // namespace

TrajectoryFormat detectTrajectoryFormat(const std::string& path) {
  std::ifstream in = openOrThrow(path);
  std::string raw;
  while (std::getline(in, raw)) {
    const std::string line = text::trim(raw);
    if (line.empty()) continue;
    // An EuRoC header ("#timestamp, p_RS_R_x [m], ...") or any comma-separated data row.
    if (line.find(',') != std::string::npos) return TrajectoryFormat::kEurocCsv;
    if (line[0] == '#') continue;  // TUM comment
    return TrajectoryFormat::kTum;
  }
  throw std::runtime_error(path + ": empty trajectory file (no data rows)");
}

std::vector<StampedPose> readTrajectory(const std::string& path) {
  if (detectTrajectoryFormat(path) == TrajectoryFormat::kTum) return readTumTrajectory(path);
  std::vector<StampedPose> out;
  for (const GroundTruthState& s : readEurocGroundTruth(path)) out.push_back({s.t, s.T_w_b});
  return out;
}

std::vector<StampedPose> readTumTrajectory(const std::string& path) {
  std::ifstream in = openOrThrow(path);
  std::vector<StampedPose> out;
  std::string raw;
  size_t line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = text::trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = text::splitWhitespace(line);
    if (f.size() != 8) {
      throw std::runtime_error(where(path, line_no) +
                               "expected 8 fields 't x y z qx qy qz qw', got " +
                               std::to_string(f.size()));
    }
    StampedPose p;
    if (!parseTimeSec(f[0], &p.t)) {
      throw std::runtime_error(where(path, line_no) + "timestamp '" + f[0] + "' is not a number");
    }
    double v[7];
    parseFinite(f, 1, 7, v, path, line_no);
    p.T_w_b = SE3(checkedQuat(v[6], v[3], v[4], v[5], path, line_no), Vec3(v[0], v[1], v[2]));
    out.push_back(p);
  }
  if (out.empty()) throw std::runtime_error(path + ": no poses in TUM trajectory");
  return out;
}

std::vector<GroundTruthState> readEurocGroundTruth(const std::string& path) {
  std::ifstream in = openOrThrow(path);
  std::vector<GroundTruthState> out;
  std::string raw;
  size_t line_no = 0;
  size_t columns = 0;  // fixed by the first data row
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = text::trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = text::split(line, ',');
    if (columns == 0) {
      columns = f.size();
      // t + p + q, optionally followed by v, b_g, b_a (three columns each).
      if (columns < 8 || columns > 17 || (columns - 8) % 3 != 0) {
        throw std::runtime_error(
            where(path, line_no) + "expected 8, 11, 14 or 17 comma-separated " +
            "columns (t[ns], p, q wxyz, [v, b_w, b_a]), got " + std::to_string(columns));
      }
    } else if (f.size() != columns) {
      throw std::runtime_error(where(path, line_no) + "expected " + std::to_string(columns) +
                               " columns like the first row, got " + std::to_string(f.size()));
    }
    GroundTruthState s;
    if (!text::parseInt64(f[0], &s.t)) {
      throw std::runtime_error(where(path, line_no) + "timestamp '" + f[0] +
                               "' is not an integer nanosecond count");
    }
    double v[16];
    parseFinite(f, 1, columns - 1, v, path, line_no);
    s.T_w_b = SE3(checkedQuat(v[3], v[4], v[5], v[6], path, line_no), Vec3(v[0], v[1], v[2]));
    if (columns >= 11) s.v_w = Vec3(v[7], v[8], v[9]);
    if (columns >= 14) s.b_g = Vec3(v[10], v[11], v[12]);
    if (columns >= 17) s.b_a = Vec3(v[13], v[14], v[15]);
    out.push_back(s);
  }
  if (out.empty()) throw std::runtime_error(path + ": no rows in EuRoC ground-truth CSV");
  return out;
}

void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses,
                        const std::vector<std::string>& header_comment) {
  AtomicFile file(path);
  for (const std::string& c : header_comment) std::fprintf(file.get(), "# %s\n", c.c_str());
  for (const StampedPose& p : poses) {
    const Vec3& t = p.T_w_b.translation();
    const Quat& q = p.T_w_b.so3();
    std::fprintf(file.get(), "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", formatTimeSec(p.t).c_str(),
                 t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  }
  file.commit();
}

void writeEurocGroundTruth(const std::string& path, const std::vector<GroundTruthState>& states) {
  AtomicFile file(path);
  std::fputs(
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
      "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
      "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
      "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n",
      file.get());
  for (const GroundTruthState& s : states) {
    const Vec3& p = s.T_w_b.translation();
    const Quat& q = s.T_w_b.so3();
    std::fprintf(file.get(), "%lld", static_cast<long long>(s.t));
    const double v[16] = {p.x(),     p.y(),     p.z(),     q.w(),     q.x(),     q.y(),
                          q.z(),     s.v_w.x(), s.v_w.y(), s.v_w.z(), s.b_g.x(), s.b_g.y(),
                          s.b_g.z(), s.b_a.x(), s.b_a.y(), s.b_a.z()};
    for (double x : v) std::fprintf(file.get(), ",%.9f", x);
    std::fputc('\n', file.get());
  }
  file.commit();
}

}  // namespace gvio
