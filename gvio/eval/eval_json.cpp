#include "gvio/eval/eval_json.hpp"

#include "gvio/core/atomic_file.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace gvio {

namespace {

nlohmann::json statsJson(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"count", s.count}};
}

}  // namespace

nlohmann::json evalToJson(const AteResult& r) {
  nlohmann::json j;
  j["ate_rmse_m"] = r.trans_m.rmse;
  j["ate_mean_m"] = r.trans_m.mean;
  j["ate_median_m"] = r.trans_m.median;
  j["ate_max_m"] = r.trans_m.max;
  j["ate_min_m"] = r.trans_m.min;
  j["ate_std_m"] = r.trans_m.std;
  j["ate_rot_rmse_deg"] = r.rot_deg.rmse;
  j["ate_rot_mean_deg"] = r.rot_deg.mean;
  j["ate_rot_max_deg"] = r.rot_deg.max;
  j["matched"] = r.matched;
  j["gt_poses"] = r.gt_poses;
  j["est_poses"] = r.est_poses;
  j["max_dt_s"] = r.max_dt_s;
  j["association"] = associationRuleName(r.association);
  j["align"] = alignmentName(r.align);
  j["scale"] = r.T_gt_est.scale;
  const Quat q(r.T_gt_est.R);
  nlohmann::json rot = nlohmann::json::array(), mat = nlohmann::json::array();
  const Mat4 M = r.T_gt_est.matrix();
  for (int i = 0; i < 3; ++i)
    rot.push_back({r.T_gt_est.R(i, 0), r.T_gt_est.R(i, 1), r.T_gt_est.R(i, 2)});
  for (int i = 0; i < 4; ++i) mat.push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
  j["alignment"] = {{"maps", "estimate frame to ground-truth frame: p_gt = scale * R * p_est + t"},
                    {"scale", r.T_gt_est.scale},
                    {"rotation", rot},
                    {"translation", {r.T_gt_est.t.x(), r.T_gt_est.t.y(), r.T_gt_est.t.z()}},
                    {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
                    {"matrix", mat}};
  if (!r.rpe.empty()) {
    nlohmann::json rpe = nlohmann::json::array();
    for (const RpeResult& e : r.rpe) {
      rpe.push_back({{"delta_m", e.delta_m},
                     {"pairs", e.trans_m.count},
                     {"trans_rmse_m", e.trans_m.rmse},
                     {"trans_mean_m", e.trans_m.mean},
                     {"trans_median_m", e.trans_m.median},
                     {"trans_max_m", e.trans_m.max},
                     {"trans_mean_pct", e.trans_mean_pct},
                     {"rot_rmse_deg", e.rot_deg.rmse},
                     {"rot_mean_deg", e.rot_deg.mean},
                     {"rot_max_deg", e.rot_deg.max},
                     {"trans_m", statsJson(e.trans_m)},
                     {"rot_deg", statsJson(e.rot_deg)}});
    }
    j["rpe"] = rpe;
  }
  return j;
}

void writeEvalJson(const std::string& path, const AteResult& r, const nlohmann::json& extra) {
  nlohmann::json j = evalToJson(r);
  if (extra.is_object()) j.update(extra);
  writeFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace gvio
