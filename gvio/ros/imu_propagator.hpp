#pragma once
// The IMU-rate odometry of `gvio ros`: the back-end's latest frame state carried forward
// with each new IMU sample (strapdown integration with the estimated biases, gravity along
// -z of the world), between two frame updates. When a frame's state arrives the samples
// after its stamp are integrated again from it.
#include <deque>

#include "gvio/core/lie.hpp"
#include "gvio/core/measurements.hpp"
#include "gvio/core/time.hpp"

namespace gvio {

struct PropagatedState {
  TimeNs t = 0;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();
  Vec3 omega_b = Vec3::Zero();  // bias-corrected angular rate of the last sample (body)
};

class ImuPropagator {
 public:
  explicit ImuPropagator(double gravity = 9.81, size_t keep_samples = 1000)
      : g_w_(0.0, 0.0, -gravity), keep_(keep_samples) {}

  // A new sample; true when it advanced a propagated state (then state() is its result).
  // Stamps that do not increase are ignored; a jump back by more than 1 s forgets the state.
  bool addImu(const ImuSample& s);
  // The back-end's state at frame time t: propagation restarts from it, through the kept
  // samples after t.
  void resetTo(TimeNs t, const SE3& T_w_b, const Vec3& v_w, const Vec3& b_g, const Vec3& b_a);
  bool hasState() const { return has_state_; }
  const PropagatedState& state() const { return state_; }
  // Forgets everything (a time reset of the input).
  void clear();

 private:
  void step(const ImuSample& s);

  Vec3 g_w_;
  size_t keep_;
  std::deque<ImuSample> recent_;
  bool has_state_ = false;
  PropagatedState state_;
  Vec3 b_g_ = Vec3::Zero(), b_a_ = Vec3::Zero();
  ImuSample last_{};  // the sample that holds over the next interval
  bool have_last_ = false;
};

}  // namespace gvio
