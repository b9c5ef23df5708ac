#pragma once
// Time is int64 nanoseconds everywhere (EuRoC stamps are ~1.4e18 ns and ns-precise).
#include <cstdint>
#include <cmath>
#include <string>

namespace gvio {

using TimeNs = int64_t;

constexpr TimeNs kNsPerSec = 1000000000LL;

inline double nsToSec(TimeNs t) { return static_cast<double>(t) * 1e-9; }

// Rounds to the nearest nanosecond. Precision: a double holds ~15.9 significant digits, so
// for absolute EuRoC times (~1.4e9 s) the result is exact only to ~0.2 us; parse text
// timestamps with parseTimeSec() instead when ns precision matters.
inline TimeNs secToNs(double s) { return static_cast<TimeNs>(std::llround(s * 1e9)); }

// Parses a decimal seconds string ("1403715273.262142976") into ns without going through a
// double, so 9-decimal TUM times round-trip exactly. Returns false on malformed input.
bool parseTimeSec(const std::string& text, TimeNs* out);

// Formats ns as seconds with exactly 9 decimals ("1403715273.262142976").
std::string formatTimeSec(TimeNs t);

}  // namespace gvio
