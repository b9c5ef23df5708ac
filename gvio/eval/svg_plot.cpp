#include "gvio/eval/svg_plot.hpp"

#include "gvio/core/atomic_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gvio {

namespace {

constexpr int kMaxDrawnPoints = 4000;
const char* kGtColour = "#444444";
const char* kEstColour = "#d62728";

struct Range {
  double lo = 0, hi = 1;
};

// An axis-aligned plot area in pixels and the data range it shows.
struct Panel {
  double x0, y0, w, h;  // pixel box (y0 = top)
  Range x, y;
  double px(double v) const { return x0 + (v - x.lo) / (x.hi - x.lo) * w; }
  double py(double v) const { return y0 + h - (v - y.lo) / (y.hi - y.lo) * h; }
};

std::string num(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", std::max(0, decimals), std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

int decimalsFor(const std::vector<double>& ticks) {
  if (ticks.size() < 2) return 2;
  const double step = ticks[1] - ticks[0];
  return std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
}


Range padded(double lo, double hi) {
  if (!(hi > lo)) {
    lo -= 0.5;
    hi += 0.5;
  }
  const double pad = 0.05 * (hi - lo);
  return {lo - pad, hi + pad};
}

void polyline(std::ostringstream& s, const Panel& p, const std::vector<double>& xs,
              const std::vector<double>& ys, const char* colour, double width) {
  const size_t stride = std::max<size_t>(1, xs.size() / kMaxDrawnPoints);
  s << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"" << width
    << "\" stroke-linejoin=\"round\" points=\"";
  for (size_t i = 0; i < xs.size(); i += stride) {
    s << num(p.px(xs[i]), 2) << "," << num(p.py(ys[i]), 2) << " ";
  }
  if (!xs.empty() && (xs.size() - 1) % stride != 0) {
    s << num(p.px(xs.back()), 2) << "," << num(p.py(ys.back()), 2);
  }
  s << "\"/>\n";
}

// Frame, grid, tick labels and axis titles of a panel.
void axes(std::ostringstream& s, const Panel& p, const std::string& xlabel,
          const std::string& ylabel) {
  s << "<rect x=\"" << p.x0 << "\" y=\"" << p.y0 << "\" width=\"" << p.w << "\" height=\"" << p.h
    << "\" fill=\"white\" stroke=\"black\"/>\n";
  const std::vector<double> xt = niceTicks(p.x.lo, p.x.hi), yt = niceTicks(p.y.lo, p.y.hi);
  const int xd = decimalsFor(xt), yd = decimalsFor(yt);
  for (double v : xt) {
    const double x = p.px(v);
    s << "<line x1=\"" << num(x, 2) << "\" y1=\"" << p.y0 << "\" x2=\"" << num(x, 2) << "\" y2=\""
      << p.y0 + p.h << "\" stroke=\"#e0e0e0\"/>\n";
    s << "<text x=\"" << num(x, 2) << "\" y=\"" << p.y0 + p.h + 16 << "\" text-anchor=\"middle\">"
      << num(v, xd) << "</text>\n";
  }
  for (double v : yt) {
    const double y = p.py(v);
    s << "<line x1=\"" << p.x0 << "\" y1=\"" << num(y, 2) << "\" x2=\"" << p.x0 + p.w << "\" y2=\""
      << num(y, 2) << "\" stroke=\"#e0e0e0\"/>\n";
    s << "<text x=\"" << p.x0 - 6 << "\" y=\"" << num(y + 4, 2) << "\" text-anchor=\"end\">"
      << num(v, yd) << "</text>\n";
  }
  s << "<text x=\"" << p.x0 + p.w / 2 << "\" y=\"" << p.y0 + p.h + 36
    << "\" text-anchor=\"middle\">" << xmlEscape(xlabel) << "</text>\n";
  const double yl = p.x0 - 52, ym = p.y0 + p.h / 2;
  s << "<text x=\"" << yl << "\" y=\"" << ym << "\" text-anchor=\"middle\" transform=\"rotate(-90 "
    << yl << " " << ym << ")\">" << xmlEscape(ylabel) << "</text>\n";
}

void legendEntry(std::ostringstream& s, double x, double y, const char* colour,
                 const std::string& label, bool dashed = false) {
  s << "<line x1=\"" << x << "\" y1=\"" << y - 4 << "\" x2=\"" << x + 24 << "\" y2=\"" << y - 4
    << "\" stroke=\"" << colour << "\" stroke-width=\"2\""
    << (dashed ? " stroke-dasharray=\"6,4\"" : "") << "/>\n<text x=\"" << x + 30 << "\" y=\"" << y
    << "\">" << xmlEscape(label) << "</text>\n";
}

void legendBox(std::ostringstream& s, double x, double y, double w, double h) {
  s << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"" << h
    << "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#bbbbbb\"/>\n";
}

// Equal-scale data ranges for the top view: the larger extent decides the scale.
void equalAspect(Panel* p, double xmin, double xmax, double ymin, double ymax) {
  Range rx = padded(xmin, xmax), ry = padded(ymin, ymax);
  const double sx = (rx.hi - rx.lo) / p->w, sy = (ry.hi - ry.lo) / p->h;
  const double s = std::max(sx, sy);
  const double cx = 0.5 * (rx.lo + rx.hi), cy = 0.5 * (ry.lo + ry.hi);
  p->x = {cx - 0.5 * s * p->w, cx + 0.5 * s * p->w};
  p->y = {cy - 0.5 * s * p->h, cy + 0.5 * s * p->h};
}

}  // namespace

std::vector<double> niceTicks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> t;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) {
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return t;
}

void writeTrajectorySvg(const std::string& path, const std::vector<StampedPose>& gt,
                        const std::vector<StampedPose>& est_aligned, const std::vector<TimeNs>& t,
                        const std::vector<double>& errors_m, const std::string& title) {
  if (t.size() != errors_m.size()) throw std::invalid_argument("writeTrajectorySvg: sizes differ");
  std::vector<double> gx, gy, ex, ey;
  for (const auto& p : gt)
    gx.push_back(p.T_w_b.translation().x()), gy.push_back(p.T_w_b.translation().y());
  for (const auto& p : est_aligned) {
    ex.push_back(p.T_w_b.translation().x());
    ey.push_back(p.T_w_b.translation().y());
  }
  const auto mm = [](const std::vector<double>& a, const std::vector<double>& b, bool max) {
    double v = max ? -1e300 : 1e300;
    for (const auto* arr : {&a, &b}) {
      for (double x : *arr) v = max ? std::max(v, x) : std::min(v, x);
    }
    return v;
  };
  const double W = 1100, H = 560;
  Panel top{80, 60, 440, 440, {}, {}};
  equalAspect(&top, mm(gx, ex, false), mm(gx, ex, true), mm(gy, ey, false), mm(gy, ey, true));
  Panel err{640, 60, 420, 440, {}, {}};
  std::vector<double> ts;
  for (TimeNs s : t) ts.push_back(nsToSec(s - (t.empty() ? 0 : t.front())));
  const double emax = errors_m.empty() ? 1.0 : *std::max_element(errors_m.begin(), errors_m.end());
  const double tmax = ts.empty() ? 0.0 : *std::max_element(ts.begin(), ts.end());
  err.x = tmax > 0 ? Range{0, tmax} : Range{0, 1};
  err.y = {0, emax > 0 ? 1.08 * emax : 1.0};
  const ErrorStats st = errorStats(errors_m);

  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" "
    << "width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
    << "fill=\"white\"/>\n";
  s << "<text x=\"" << W / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"16\">"
    << xmlEscape(title.empty() ? "gvio eval" : title) << "</text>\n";
  s << "<text x=\"" << top.x0 + top.w / 2 << "\" y=\"50\" text-anchor=\"middle\">top view (x-y), "
    << "equal scale</text>\n";
  axes(s, top, "x [m]", "y [m]");
  polyline(s, top, gx, gy, kGtColour, 1.5);
  polyline(s, top, ex, ey, kEstColour, 1.2);
  if (!gx.empty()) {
    s << "<circle cx=\"" << num(top.px(gx[0]), 2) << "\" cy=\"" << num(top.py(gy[0]), 2)
      << "\" r=\"4\" fill=\"none\" stroke=\"black\"/>\n";
  }
  legendBox(s, top.x0 + 4, top.y0 + 4, 150, 58);
  legendEntry(s, top.x0 + 10, top.y0 + 20, kGtColour, "ground truth");
  legendEntry(s, top.x0 + 10, top.y0 + 38, kEstColour, "estimate (aligned)");
  s << "<text x=\"" << top.x0 + 10 << "\" y=\"" << top.y0 + 56 << "\">o start</text>\n";

  s << "<text x=\"" << err.x0 + err.w / 2 << "\" y=\"50\" text-anchor=\"middle\">position error "
    << "after alignment</text>\n";
  axes(s, err, "time [s] since the first matched pose", "ATE [m]");
  polyline(s, err, ts, errors_m, kEstColour, 1.2);
  const double yr = err.py(st.rmse);
  s << "<line x1=\"" << err.x0 << "\" y1=\"" << num(yr, 2) << "\" x2=\"" << err.x0 + err.w
    << "\" y2=\"" << num(yr, 2) << "\" stroke=\"#1f77b4\" stroke-width=\"1.5\" "
    << "stroke-dasharray=\"6,4\"/>\n";
  legendBox(s, err.x0 + 4, err.y0 + 4, 190, 58);
  legendEntry(s, err.x0 + 10, err.y0 + 20, kEstColour, "error");
  legendEntry(s, err.x0 + 10, err.y0 + 38, "#1f77b4", "RMSE " + num(st.rmse, 4) + " m", true);
  s << "<text x=\"" << err.x0 + 10 << "\" y=\"" << err.y0 + 56 << "\">" << st.count
    << " poses, max " << num(st.max, 4) << " m</text>\n</svg>\n";

  writeFileAtomic(path, s.str());
}

void writeTrajectorySvg(const std::string& path, const AteResult& r, const std::string& title) {
  writeTrajectorySvg(path, r.gt_matched, r.est_aligned, r.t, r.errors_m, title);
}

std::string xmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

}  // namespace gvio
