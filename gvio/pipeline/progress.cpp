#include "gvio/pipeline/progress.hpp"

#include <sys/resource.h>
#include <unistd.h>

namespace gvio {

ProgressBar::ProgressBar(size_t total, bool enabled, std::FILE* out)
    : total_(total), enabled_(enabled), tty_(isatty(fileno(out)) != 0), out_(out) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

void ProgressBar::update(size_t done) {
  if (!enabled_ || total_ == 0) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double fps = elapsed > 0 ? done / elapsed : 0.0;
  const double left = fps > 0 ? (total_ - std::min(done, total_)) / fps : 0.0;
  if (tty_) {
    if (std::chrono::duration<double>(now - last_draw_).count() < 0.1 && done < total_) return;
    last_draw_ = now;
    const int width = 30;
    const int filled = static_cast<int>(width * std::min(1.0, double(done) / total_));
    std::fprintf(out_, "\r[%s%s] %zu/%zu frames  %5.1f fps  %4.0f s left ",
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done,
                 total_, fps, left);
    std::fflush(out_);
  } else {
    const int decile = static_cast<int>(10.0 * done / total_);
    if (decile <= last_decile_) return;
    last_decile_ = decile;
    std::fprintf(out_, "progress: %zu/%zu frames, %.1f fps, %.0f s left\n", done, total_, fps,
                 left);
  }
}

void ProgressBar::finish(const std::string& suffix) {
  if (!enabled_) return;
  if (tty_) std::fprintf(out_, "\n");
  if (!suffix.empty()) std::fprintf(out_, "%s\n", suffix.c_str());
  std::fflush(out_);
}

double peakMemoryMiB() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // Linux reports KiB
}

}  // namespace gvio
