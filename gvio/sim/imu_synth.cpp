#include "gvio/sim/imu_synth.hpp"

#include <cmath>
#include <stdexcept>

#include "gvio/sim/rng.hpp"

namespace gvio::sim {

ImuSample idealImu(const SplineTrajectory& traj, TimeNs t) {
  const KinematicState k = traj.at(t);
  ImuSample s;
  s.t = t;
  s.gyro = k.omega_b;
  s.accel = k.T_w_b.so3().conjugate() * (k.a_w - gravityWorld());
  return s;
}

ImuSynthResult synthesizeImu(const SplineTrajectory& traj, TimeNs t0, TimeNs t1, double rate_hz,
                             const ImuCalibration& noise, bool noise_free, uint64_t seed,
                             const ImuSynthOptions& options) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("synthesizeImu: rate_hz must be > 0");
  const TimeNs step = static_cast<TimeNs>(std::llround(1e9 / rate_hz));
  const double dt = nsToSec(step);
  const bool quiet = noise_free || options.noise_free;
  Rng rng = Rng::derive(seed, 0x696d75ULL);
  auto randn3 = [&rng] { return Vec3(rng.normal(), rng.normal(), rng.normal()); };

  const double sg = noise.gyro_noise_density / std::sqrt(dt);
  const double sa = noise.accel_noise_density / std::sqrt(dt);
  const double sbg = noise.gyro_random_walk * std::sqrt(dt);
  const double sba = noise.accel_random_walk * std::sqrt(dt);
  Vec3 bg = Vec3::Zero(), ba = Vec3::Zero();
  if (!quiet) {
    bg = options.initial_gyro_bias_sigma * randn3();
    ba = options.initial_accel_bias_sigma * randn3();
  }

  ImuSynthResult out;
  const size_t n = t1 >= t0 ? static_cast<size_t>((t1 - t0) / step) + 1 : 0;
  out.samples.reserve(n);
  out.gyro_bias.reserve(n);
  out.accel_bias.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    const TimeNs t = t0 + static_cast<TimeNs>(k) * step;
    ImuSample s = idealImu(traj, t);
    Vec3 step_g = Vec3::Zero(), step_a = Vec3::Zero();
    if (options.errors) {
      options.errors->apply(&s);
      options.errors->stepBias(t, &step_g, &step_a);
      s.gyro += step_g;
      s.accel += step_a;
    }
    if (!quiet) {
      s.gyro += bg + sg * randn3();
      s.accel += ba + sa * randn3();
    }
    out.samples.push_back(s);
    out.gyro_bias.push_back(bg + step_g);
    out.accel_bias.push_back(ba + step_a);
    if (!quiet) {
      bg += sbg * randn3();
      ba += sba * randn3();
    }
  }
  return out;
}

std::vector<GroundTruthState> groundTruthStates(const SplineTrajectory& traj,
                                                const ImuSynthResult& imu) {
  std::vector<GroundTruthState> gt;
  gt.reserve(imu.samples.size());
  for (size_t k = 0; k < imu.samples.size(); ++k) {
    const KinematicState ks = traj.at(imu.samples[k].t);
    GroundTruthState g;
    g.t = imu.samples[k].t;
    g.T_w_b = ks.T_w_b;
    g.v_w = ks.v_w;
    g.b_g = imu.gyro_bias[k];
    g.b_a = imu.accel_bias[k];
    gt.push_back(g);
  }
  return gt;
}

}  // namespace gvio::sim
