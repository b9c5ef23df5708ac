#pragma once
// Self-contained SVG figures (no scripts, no external fonts or files): opens in any browser.
#include <string>
#include <vector>

#include "gvio/eval/ate.hpp"

namespace gvio {

// Two panels: left, the top view (x-y, equal scale, metres) of `gt` and `est_aligned` with
// start markers and a legend; right, the position error over time (seconds from the first
// stamp) with its RMSE as a dashed line. `t` and `errors_m` have one entry per pose of
// `est_aligned`. Long trajectories are decimated for drawing only. Throws
// std::runtime_error naming the file when it cannot be written.
void writeTrajectorySvg(const std::string& path, const std::vector<StampedPose>& gt,
                        const std::vector<StampedPose>& est_aligned, const std::vector<TimeNs>& t,
                        const std::vector<double>& errors_m, const std::string& title = "");
// The same from an evaluation (its matched ground truth and aligned estimate).
void writeTrajectorySvg(const std::string& path, const AteResult& r, const std::string& title = "");

// Tick positions for an axis over [lo, hi]: about `target` ticks at 1, 2 or 5 x 10^k.
std::vector<double> niceTicks(double lo, double hi, int target = 6);

// Text safe inside XML/HTML elements and attribute values: < > & " as entities (the SVG
// plots' labels and the HTML report's title).
std::string xmlEscape(const std::string& s);

}  // namespace gvio
