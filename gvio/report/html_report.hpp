#pragma once
// report.html: one self-contained page per run folder (and per `gvio bench` folder) with
// interactive plots and a 3D view of the trajectory, the landmarks and the Gaussian map.
// The page's code is web/report/*.{js,css}; its libraries come from npm (web/node_modules,
// pinned by web/package-lock.json, installed by scripts/setup.sh) and are inlined when the
// file is written, so the report opens offline from a file. docs/report.md has the layout
// and the data object the page receives.
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "gvio/mapping/gaussian.hpp"

namespace gvio {

struct HtmlReportOptions {
  std::string web_dir;        // web/: report/ and node_modules/
  size_t max_splats = 40000;  // the map is subsampled to this many Gaussians for the view
  size_t max_landmarks = 20000;
  size_t max_gt_points = 5000;
  size_t max_ellipsoids = 300;
};

// The page's libraries are not installed (web/node_modules missing): not a failed run, the
// caller warns and goes on. The message names the missing file and how to install.
struct MissingWebAssets : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The data object of a run folder (docs/report.md): report.json is required; trajectory.txt,
// frames.csv, config.yaml, landmarks.ply, map.ply and the ground truth named in report.json
// are used when present. Throws std::runtime_error naming a file that exists but is invalid.
nlohmann::json runReportData(const std::string& run_dir, const HtmlReportOptions& opt);

// The data object of a `gvio bench` folder: runs.csv required, table.md and timing.md if present.
nlohmann::json benchReportData(const std::string& bench_dir);

// The HTML page for a data object: the libraries and web/report/ inlined, the data as JSON.
// Throws MissingWebAssets when a library or page file is missing.
std::string renderHtmlReport(const nlohmann::json& data, const HtmlReportOptions& opt);

// Writes DIR/report.html atomically from the folder's files; returns its path. Throws
// MissingWebAssets, or std::runtime_error naming the file that could not be read or written.
std::string writeRunHtmlReport(const std::string& run_dir, const HtmlReportOptions& opt);
std::string writeBenchHtmlReport(const std::string& bench_dir, const HtmlReportOptions& opt);

// The antimatter15 `.splat` encoding of Gaussians (32 bytes each: position 3 x f32, scale
// 3 x f32 (1 sigma), RGBA u8 with A = opacity, rotation w x y z as u8 (q * 128 + 128)); the
// colour is 3DGS's 0.5 + C0 * f_dc.
std::string encodeSplats(const std::vector<Gaussian>& gaussians);
// Standard base64 (RFC 4648, with padding).
std::string base64Encode(const std::string& bytes);

}  // namespace gvio
