#pragma once
// Trajectory files. TUM: `t[s] x y z qx qy qz qw` (body in world). EuRoC ground truth CSV:
// `#timestamp [ns], p_RS_R_x.., q_RS_w q_RS_x q_RS_y q_RS_z, v.., b_w.., b_a..`.
#include <string>
#include <vector>

#include "gvio/core/lie.hpp"
#include "gvio/core/time.hpp"

namespace gvio {

struct StampedPose {
  TimeNs t = 0;
  SE3 T_w_b;
};

struct GroundTruthState {
  TimeNs t = 0;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();
  Vec3 b_g = Vec3::Zero();
  Vec3 b_a = Vec3::Zero();
};

enum class TrajectoryFormat { kTum, kEurocCsv };

// Detects the format from the content (comma-separated ns stamps vs. space-separated
// seconds). Throws std::runtime_error naming the file and line on malformed rows.
TrajectoryFormat detectTrajectoryFormat(const std::string& path);
std::vector<StampedPose> readTrajectory(const std::string& path);
std::vector<StampedPose> readTumTrajectory(const std::string& path);
std::vector<GroundTruthState> readEurocGroundTruth(const std::string& path);

// `header_comment` lines (without '#') are written first, e.g. "partial: true".
void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses,
                        const std::vector<std::string>& header_comment = {});
// Exactly EuRoC's state_groundtruth_estimate0/data.csv layout.
void writeEurocGroundTruth(const std::string& path, const std::vector<GroundTruthState>& states);

}  // namespace gvio
