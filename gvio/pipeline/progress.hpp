#pragma once
// Terminal progress: frames done, frames per second, time left. On a terminal it redraws one
// line; otherwise (logs, CI) it prints a line every 10%.
#include <chrono>
#include <cstdio>
#include <string>

namespace gvio {

class ProgressBar {
 public:
  ProgressBar(size_t total, bool enabled, std::FILE* out = stderr);
  void update(size_t done);
  void finish(const std::string& suffix = "");

 private:
  size_t total_;
  bool enabled_;
  bool tty_;
  std::FILE* out_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// Peak resident memory of this process in MiB (getrusage).
double peakMemoryMiB();

}  // namespace gvio
