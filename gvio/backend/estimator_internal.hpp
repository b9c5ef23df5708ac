#pragma once
// Internal data of Estimator (shared by its estimator*.cpp files).
#include <ceres/cost_function.h>

#include <array>
#include <memory>
#include <unordered_map>
#include <vector>

#include "gvio/backend/estimator.hpp"
#include "gvio/backend/factors.hpp"

namespace gvio {

struct Estimator::FrameState {
  TimeNs t = 0;
  int frame_index = 0;
  bool keyframe = false;
  // Zero-velocity test passed: the platform stood still from the previous state to this one
  // (a zero-motion factor joins them when backend.zupt.enabled).
  bool is_static = false;
  std::array<double, 7> pose{};                     // t_w_b, q_w_b (x y z w)
  std::array<double, 9> sb{};                       // v_w, b_g, b_a
  std::shared_ptr<ImuPreintegrator> imu_from_prev;  // null for the oldest state
  std::unordered_map<int64_t, FeatureObservation> obs;
  // First-estimate linearization points, set when a block first enters the prior.
  bool has_fej_pose = false, has_fej_sb = false;
  std::array<double, 7> fej_pose{};
  std::array<double, 9> fej_sb{};
};

struct Estimator::Landmark {
  int64_t id = -1;
  FrameState* host = nullptr;
  Vec3 bearing = Vec3::UnitZ();  // unit, host left camera
  double inv_depth = 1.0;
  // Cache of Estimator::bearingVelocity (the same for every visual term of the landmark):
  // valid while the host observation's forward velocity and the frame interval are as when
  // it was computed.
  mutable bool bv_valid = false, bv_forward = false;
  mutable double bv_frame_dt = 0.0;
  mutable Vec3 bv_f0 = Vec3::Zero(), bv_f1 = Vec3::Zero();
};

struct Estimator::Prior {
  // A frame's pose or speed-bias block, or (scalar set, frame null) a scalar state such as
  // the time offset.
  struct Block {
    FrameState* frame;
    bool is_pose;
    double* scalar = nullptr;
    double* ptr() const {
      return scalar ? scalar : is_pose ? frame->pose.data() : frame->sb.data();
    }
    int size() const { return scalar ? 1 : is_pose ? kPoseSize : kSpeedBiasSize; }
  };
  std::vector<Block> blocks;
  std::vector<std::vector<double>> x_bar;
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  ceres::CostFunction* makeCost() const;
  std::vector<double*> params() const;
};

// One visual observation of a landmark: the host's right camera, or camera `cam` of a
// target frame newer than the host.
struct VisualTerm {
  Estimator::FrameState* target = nullptr;
  int cam = 0;
  bool host_right = false;
  const FeatureObservation* obs = nullptr;
};

}  // namespace gvio
