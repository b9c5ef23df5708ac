#include "gvio/sim/imu_errors.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "gvio/sim/rng.hpp"

namespace gvio::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.81;

double signedUniform(Rng* rng, double lo, double hi) {
  const double v = rng->uniform(lo, hi);
  return rng->uniform() < 0.5 ? -v : v;
}

// Rows: unit sensing axes e_i + sum_j m_ij e_j over the allowed (i, j) (normalized).
Mat3 misalignedAxes(Rng* rng, double level, bool lower_only) {
  using L = ImuErrorLevelOne;
  Mat3 m = Mat3::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i == j || (lower_only && j > i)) continue;
      m(i, j) = level * signedUniform(rng, L::kMisalignMinDeg, L::kMisalignMaxDeg) * kDeg;
    }
    m.row(i).normalize();
  }
  return m;
}

Vec3 randomUnit(Rng* rng) {
  Vec3 v(rng->normal(), rng->normal(), rng->normal());
  return v.norm() > 1e-12 ? Vec3(v.normalized()) : Vec3::UnitX();
}

}  // namespace

ImuErrorTerms parseImuErrorTerms(const std::string& list) {
  ImuErrorTerms t{false, false, false, false};
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "scale") {
      t.scale = true;
    } else if (item == "misalignment") {
      t.misalignment = true;
    } else if (item == "gsensitivity") {
      t.g_sensitivity = true;
    } else if (item == "steps") {
      t.bias_steps = true;
    } else if (!item.empty()) {
      throw std::invalid_argument("--imu-error-terms: unknown term '" + item +
                                  "' (scale, misalignment, gsensitivity, steps)");
    }
  }
  return t;
}

std::string toString(const ImuErrorTerms& t) {
  const bool on[4] = {t.scale, t.misalignment, t.g_sensitivity, t.bias_steps};
  const char* const names[4] = {"scale", "misalignment", "gsensitivity", "steps"};
  std::string s;
  for (int i = 0; i < 4; ++i)
    if (on[i]) s += (s.empty() ? "" : ",") + std::string(names[i]);
  return s.empty() ? "none" : s;
}

bool ImuErrors::any() const {
  return !scale_g.isZero() || !scale_a.isZero() || !axes_g.isIdentity() || !axes_a.isIdentity() ||
         !g_sens.isZero() || !steps.empty();
}

void ImuErrors::stepBias(TimeNs t, Vec3* gyro, Vec3* accel) const {
  *gyro = Vec3::Zero();
  *accel = Vec3::Zero();
  for (const BiasStep& s : steps) {
    if (s.t > t) break;
    *gyro += s.d_gyro;
    *accel += s.d_accel;
  }
}

void ImuErrors::apply(ImuSample* s) const {
  const Vec3 w = s->gyro, f = s->accel;
  s->gyro = gyroMatrix() * w + g_sens * f;
  s->accel = accelMatrix() * f;
}

std::string ImuErrors::yaml() const {
  std::ostringstream o;
  o << std::setprecision(17);
  auto vec = [&o](const char* key, const Vec3& v) {
    o << key << ": [" << v.x() << ", " << v.y() << ", " << v.z() << "]\n";
  };
  auto mat = [&o](const char* key, const Mat3& m) {
    o << key << ": [";
    for (int i = 0; i < 9; ++i) o << (i ? ", " : "") << m(i / 3, i % 3);
    o << "]\n";
  };
  o << "# gyro = (I + S_g) M_g w + G_g f + b_g + n_g; accel = (I + S_a) M_a f + b_a + n_a\n"
    << "imu_errors_level: " << level << "\n";
  vec("gyro_scale", scale_g);
  vec("accel_scale", scale_a);
  mat("gyro_axes", axes_g);  // row-major; rows = unit sensing axes in the body frame
  mat("accel_axes", axes_a);
  mat("gyro_g_sensitivity", g_sens);  // rad/s per m/s^2, row-major
  o << "# bias steps: t [ns], d_gyro [rad/s] x y z, d_accel [m/s^2] x y z\n"
    << "bias_steps: [";
  for (size_t i = 0; i < steps.size(); ++i) {
    const BiasStep& s = steps[i];
    o << (i ? ",\n  " : "\n  ") << "[" << s.t << ", " << s.d_gyro.x() << ", " << s.d_gyro.y()
      << ", " << s.d_gyro.z() << ", " << s.d_accel.x() << ", " << s.d_accel.y() << ", "
      << s.d_accel.z() << "]";
  }
  o << "]\n";
  return o.str();
}

ImuErrors makeImuErrors(double level, const ImuErrorTerms& terms, uint64_t seed, TimeNs t0,
                        TimeNs t1) {
  if (!(level >= 0.0 && level <= 1.0))
    throw std::invalid_argument("--imu-errors: level must be in [0, 1]");
  using L = ImuErrorLevelOne;
  ImuErrors e;
  e.level = level;
  if (level == 0.0) return e;
  // One stream per term, so switching a term off leaves the others as they were.
  Rng rs = Rng::derive(seed, 0x696d7565ULL, 1), rm = Rng::derive(seed, 0x696d7565ULL, 2);
  Rng rg = Rng::derive(seed, 0x696d7565ULL, 3), rb = Rng::derive(seed, 0x696d7565ULL, 4);
  if (terms.scale) {
    for (int i = 0; i < 3; ++i)
      e.scale_g[i] = level * signedUniform(&rs, L::kScaleMin, L::kScaleMax);
    for (int i = 0; i < 3; ++i)
      e.scale_a[i] = level * signedUniform(&rs, L::kScaleMin, L::kScaleMax);
  }
  if (terms.misalignment) {
    e.axes_g = misalignedAxes(&rm, level, false);
    e.axes_a = misalignedAxes(&rm, level, true);
  }
  if (terms.g_sensitivity) {
    for (int i = 0; i < 9; ++i)
      e.g_sens(i / 3, i % 3) =
          level * signedUniform(&rg, L::kGSensMinDegPerSPerG, L::kGSensMaxDegPerSPerG) * kDeg / kG;
  }
  if (terms.bias_steps) {
    for (TimeNs t = t0 + secToNs(rb.uniform(L::kStepIntervalMinS, L::kStepIntervalMaxS)); t <= t1;
         t += secToNs(rb.uniform(L::kStepIntervalMinS, L::kStepIntervalMaxS))) {
      BiasStep s;
      s.t = t;
      s.d_gyro = level * L::kGyroStep * randomUnit(&rb);
      s.d_accel = level * L::kAccelStep * randomUnit(&rb);
      e.steps.push_back(s);
    }
  }
  return e;
}

}  // namespace gvio::sim
