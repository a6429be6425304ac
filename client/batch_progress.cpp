// The batch progress bar and lines (client/batch_progress.h).
#include "batch_progress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace polarctl {

std::string duration_text(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds))
    return "-";
  const long s = std::lround(seconds);
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

std::string progress_line(const BatchProgress &p) {
  char text[96];
  std::snprintf(text, sizeof text, "%llu/%llu frames, %.1f fps, ETA %s", static_cast<unsigned long long>(p.done),
                static_cast<unsigned long long>(p.total), p.fps(),
                p.this_run ? duration_text(p.eta_s()).c_str() : "-");
  return text;
}

std::string progress_bar(const BatchProgress &p, int width) {
  const double fraction = p.total ? std::clamp(double(p.done) / double(p.total), 0.0, 1.0) : 1.0;
  const int filled = int(std::floor(fraction * width));
  char text[96];
  std::snprintf(text, sizeof text, "] %*llu/%llu frames  %.1f fps  ETA %s",
                int(std::to_string(p.total).size()), static_cast<unsigned long long>(p.done),
                static_cast<unsigned long long>(p.total), p.fps(),
                p.this_run ? duration_text(p.eta_s()).c_str() : "-");
  return "[" + std::string(std::size_t(filled), '#') + std::string(std::size_t(width - filled), '.') + text;
}

void ProgressReporter::update(const BatchProgress &p) {
  last_ = p;
  if (terminal_) {
    // A redraw costs a write to the terminal; five a second is smooth enough.
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && p.done != p.total && now - last_draw_ < std::chrono::milliseconds(200))
      return;
    last_draw_ = now;
    out_ << "\r" << progress_bar(p) << "\x1b[K" << std::flush;
    drawn_ = true;
  } else if (p.this_run % every_ == 0 || p.done == p.total) {
    out_ << progress_line(p) << "\n" << std::flush;
  }
}

void ProgressReporter::finish() {
  if (terminal_ && drawn_)
    out_ << "\n" << std::flush;
  drawn_ = false;
}

} // namespace polarctl
