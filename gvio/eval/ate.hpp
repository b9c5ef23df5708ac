#pragma once
// Trajectory evaluation: association by time, Umeyama alignment, absolute trajectory error
// (ATE) and relative pose error (RPE) over travelled distances. See docs/evaluation.md.
#include <string>
#include <vector>

#include "gvio/eval/association.hpp"
#include "gvio/core/umeyama.hpp"
#include "gvio/io/trajectory_io.hpp"

namespace gvio {

enum class Alignment { kNone, kSe3, kSim3 };

// "none" | "se3" | "sim3" (case-insensitive); throws std::invalid_argument otherwise.
Alignment parseAlignment(const std::string& s);
std::string alignmentName(Alignment a);

enum class AssociationRule {
  kEvo,        // associateByTime: nearest stamp, evo's rule (default)
  kTumGreedy,  // associateGreedyUnique: TUM's associate.py / evaluate_ate.py
};
// "evo" | "tum"; throws std::invalid_argument otherwise.
AssociationRule parseAssociationRule(const std::string& s);
std::string associationRuleName(AssociationRule a);

struct EvalOptions {
  double max_dt_s = 0.01;  // association tolerance (evo's default; TUM's script uses 0.02)
  AssociationRule association = AssociationRule::kEvo;
  Alignment align = Alignment::kSe3;
  std::vector<double> rpe_deltas_m;  // empty: no RPE
};

// Statistics of a set of errors, as evo reports them (std is the population std).
struct ErrorStats {
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0;
  size_t count = 0;
};
ErrorStats errorStats(std::vector<double> errors);

// RPE for one travelled distance `delta_m` (KITTI odometry devkit / rpg_trajectory_evaluation
// style): every matched pose i starts a segment that ends at the first pose j whose
// travelled ground-truth distance from i reaches delta_m; the error is
// E = (G_i^-1 G_j)^-1 (A_i^-1 A_j) with A the aligned estimate.
struct RpeResult {
  double delta_m = 0;
  ErrorStats trans_m;         // |t(E)|
  ErrorStats rot_deg;         // angle(R(E))
  double trans_mean_pct = 0;  // mean |t(E)| / delta_m * 100
};

struct AteResult {
  size_t gt_poses = 0, est_poses = 0;
  size_t matched = 0;
  double max_dt_s = 0;
  AssociationRule association = AssociationRule::kEvo;
  Alignment align = Alignment::kSe3;
  Sim3Transform T_gt_est;  // estimate frame -> ground-truth frame (identity for kNone)
  ErrorStats trans_m;      // position error after alignment
  ErrorStats rot_deg;      // orientation error after alignment
  // Per matched pair, in association order (evo: the shorter trajectory's; tum: by gt time):
  std::vector<TimeNs> t;                 // estimate stamps
  std::vector<double> errors_m;          // position errors
  std::vector<StampedPose> gt_matched;   // ground-truth poses
  std::vector<StampedPose> est_aligned;  // estimate poses mapped by T_gt_est
  std::vector<RpeResult> rpe;            // one per options.rpe_deltas_m
};

// Throws std::runtime_error when fewer than 3 poses are matched (or alignment is degenerate).
AteResult evaluateAte(const std::vector<StampedPose>& gt, const std::vector<StampedPose>& est,
                      const EvalOptions& options = {});

// gt and est are already matched pose by pose (same length, time order).
std::vector<RpeResult> evaluateRpe(const std::vector<StampedPose>& gt,
                                   const std::vector<StampedPose>& est,
                                   const std::vector<double>& deltas_m);

}  // namespace gvio
