#pragma once
// JSON form of an evaluation (the `gvio eval --json` file, also embedded by the pipeline's
// report.json). Keys are listed in docs/evaluation.md.
#include <nlohmann/json.hpp>
#include <string>

#include "gvio/eval/ate.hpp"

namespace gvio {

// Summary only (no per-pose arrays): ate_*_m, ate_rot_*_deg, matched, align, scale,
// max_dt_s, gt_poses, est_poses, alignment {scale, rotation, translation, quaternion_wxyz,
// matrix}, and rpe [...] when it was computed.
nlohmann::json evalToJson(const AteResult& r);

// Writes evalToJson(r) merged with `extra` (e.g. {"gt_file": ..., "est_file": ...}).
// Throws std::runtime_error naming the file when it cannot be written.
void writeEvalJson(const std::string& path, const AteResult& r,
                   const nlohmann::json& extra = nlohmann::json::object());

}  // namespace gvio
