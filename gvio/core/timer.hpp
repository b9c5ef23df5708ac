#pragma once
// Per-scope wall-clock timers: a ScopedTimer adds its duration to a named statistic in a
// TimerRegistry (count, mean, std, max in ms). One registry per module instance; no globals.
#include <chrono>
#include <map>
#include <mutex>
#include <string>

namespace gvio {

struct TimerStats {
  long count = 0;
  double mean_ms = 0.0;
  double m2 = 0.0;  // Welford's running sum of squared deviations
  double max_ms = 0.0;
  double total_ms = 0.0;
  double stdMs() const;
  void add(double ms);
};

class TimerRegistry {
 public:
  TimerRegistry() = default;
  // Copies are snapshots (the mutex itself is not copied).
  TimerRegistry(const TimerRegistry& o) : stats_(o.snapshot()) {}
  TimerRegistry& operator=(const TimerRegistry& o) {
    if (this != &o) {
      auto snap = o.snapshot();
      std::lock_guard<std::mutex> lock(mutex_);
      stats_ = std::move(snap);
    }
    return *this;
  }
  void add(const std::string& name, double ms);
  std::map<std::string, TimerStats> snapshot() const;
  TimerStats get(const std::string& name) const;
  void merge(const TimerRegistry& other, const std::string& prefix = "");
  // A fixed-width table, one line per timer.
  std::string table() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, TimerStats> stats_;
};

class ScopedTimer {
 public:
  ScopedTimer(TimerRegistry* reg, std::string name)
      : reg_(reg), name_(std::move(name)), start_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() { stop(); }
  // Stops early; returns elapsed ms. Later calls do nothing.
  double stop();
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  TimerRegistry* reg_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
  bool stopped_ = false;
};

}  // namespace gvio
