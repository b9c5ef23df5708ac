#include "gvio/ros/imu_propagator.hpp"

namespace gvio {

namespace {
constexpr TimeNs kJumpBack = 1000000000;  // 1 s
}  // namespace

void ImuPropagator::clear() {
  recent_.clear();
  has_state_ = have_last_ = false;
}

// Over [state_.t, s.t] the previous sample's rates hold (zero-order hold, as the gyro prior
// of the front-end integrates).
void ImuPropagator::step(const ImuSample& s) {
  if (!have_last_ || s.t <= state_.t) {
    last_ = s;
    have_last_ = true;
    return;
  }
  const double dt = nsToSec(s.t - state_.t);
  const Mat3 R = state_.T_w_b.rotation();
  const Vec3 w = last_.gyro - b_g_;
  const Vec3 a_w = R * (last_.accel - b_a_) + g_w_;
  const Vec3 p = state_.T_w_b.translation() + state_.v_w * dt + 0.5 * a_w * dt * dt;
  state_.v_w += a_w * dt;
  state_.T_w_b = SE3(Quat(R * so3::exp(w * dt)).normalized(), p);
  state_.omega_b = s.gyro - b_g_;
  state_.t = s.t;
  last_ = s;
}

bool ImuPropagator::addImu(const ImuSample& s) {
  if (!recent_.empty() && s.t <= recent_.back().t) {
    if (recent_.back().t - s.t <= kJumpBack) return false;  // out of order: dropped
    clear();  // a replay or a restarted driver: wait for the next frame state
  }
  recent_.push_back(s);
  while (recent_.size() > keep_) recent_.pop_front();
  if (!has_state_) return false;
  const TimeNs before = state_.t;
  step(s);
  return state_.t > before;
}

void ImuPropagator::resetTo(TimeNs t, const SE3& T_w_b, const Vec3& v_w, const Vec3& b_g,
                            const Vec3& b_a) {
  has_state_ = true;
  state_ = PropagatedState{t, T_w_b, v_w, Vec3::Zero()};
  b_g_ = b_g;
  b_a_ = b_a;
  have_last_ = false;
  // The sample holding at t is the last one at or before it.
  for (const ImuSample& s : recent_) {
    if (s.t <= t) {
      last_ = s;
      have_last_ = true;
      state_.omega_b = s.gyro - b_g_;
      continue;
    }
    step(s);
  }
}

}  // namespace gvio
