#include "gvio/core/timer.hpp"

#include <cmath>
#include <cstdio>

namespace gvio {

void TimerStats::add(double ms) {
  ++count;
  const double d = ms - mean_ms;
  mean_ms += d / count;
  m2 += d * (ms - mean_ms);
  if (ms > max_ms) max_ms = ms;
  total_ms += ms;
}

double TimerStats::stdMs() const { return count > 1 ? std::sqrt(m2 / (count - 1)) : 0.0; }

void TimerRegistry::add(const std::string& name, double ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  stats_[name].add(ms);
}

std::map<std::string, TimerStats> TimerRegistry::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

TimerStats TimerRegistry::get(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = stats_.find(name);
  return it == stats_.end() ? TimerStats{} : it->second;
}

void TimerRegistry::merge(const TimerRegistry& other, const std::string& prefix) {
  const auto snap = other.snapshot();
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [name, s] : snap) {
    TimerStats& t = stats_[prefix + name];
    // Chan et al. parallel combination of Welford statistics.
    const long n = t.count + s.count;
    if (n == 0) continue;
    const double d = s.mean_ms - t.mean_ms;
    t.m2 += s.m2 + d * d * static_cast<double>(t.count) * s.count / n;
    t.mean_ms += d * s.count / n;
    t.count = n;
    t.max_ms = std::max(t.max_ms, s.max_ms);
    t.total_ms += s.total_ms;
  }
}

std::string TimerRegistry::table() const {
  std::string out;
  char line[160];
  std::snprintf(line, sizeof(line), "%-28s %8s %9s %9s %9s\n", "timer", "count", "mean ms",
                "std ms", "max ms");
  out += line;
  for (const auto& [name, s] : snapshot()) {
    std::snprintf(line, sizeof(line), "%-28s %8ld %9.3f %9.3f %9.3f\n", name.c_str(), s.count,
                  s.mean_ms, s.stdMs(), s.max_ms);
    out += line;
  }
  return out;
}

double ScopedTimer::stop() {
  if (stopped_) return 0.0;
  stopped_ = true;
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  if (reg_) reg_->add(name_, ms);
  return ms;
}

}  // namespace gvio
