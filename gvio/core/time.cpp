#include "gvio/core/time.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace gvio {
namespace {
// The most whole seconds an int64 nanosecond stamp holds (9223372036.854775807 s).
constexpr int64_t kMaxWholeSec = std::numeric_limits<int64_t>::max() / kNsPerSec;
}  // namespace

bool parseTimeSec(const std::string& text, TimeNs* out) {
  size_t i = 0;
  while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  bool neg = false;
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) neg = text[i++] == '-';
  int64_t whole = 0;
  int digits = 0;
  while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
    whole = whole * 10 + (text[i++] - '0');
    if (whole > kMaxWholeSec) return false;  // would overflow int64 ns
    ++digits;
  }
  int64_t frac = 0;
  int frac_digits = 0;
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
      if (frac_digits < 9) {
        frac = frac * 10 + (text[i] - '0');
        ++frac_digits;
      } else if (frac_digits == 9) {
        if (text[i] >= '5') ++frac;  // round on the 10th digit
        ++frac_digits;
      }
      ++digits;
      ++i;
    }
  }
  if (digits == 0) return false;
  // Exponent notation is valid TUM too (rare); fall back to double for it.
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || !std::isfinite(v) || std::fabs(v) >= double(kMaxWholeSec)) return false;
    *out = secToNs(v);
    return true;
  }
  while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  if (i != text.size()) return false;
  for (int k = std::min(frac_digits, 9); k < 9; ++k) frac *= 10;
  if (frac > std::numeric_limits<int64_t>::max() - whole * kNsPerSec) return false;
  const int64_t ns = whole * kNsPerSec + frac;
  *out = neg ? -ns : ns;
  return true;
}

std::string formatTimeSec(TimeNs t) {
  char buf[48];
  const bool neg = t < 0;
  const uint64_t a = neg ? static_cast<uint64_t>(-t) : static_cast<uint64_t>(t);
  std::snprintf(buf, sizeof(buf), "%s%llu.%09llu", neg ? "-" : "",
                static_cast<unsigned long long>(a / kNsPerSec),
                static_cast<unsigned long long>(a % kNsPerSec));
  return buf;
}

}  // namespace gvio
