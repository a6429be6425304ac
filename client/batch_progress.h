#pragma once
// The progress of polarctl demosaic's batch mode: on a terminal one bar redrawn in place
// (frames, fps, ETA), at most a few times a second; otherwise (a log, a pipe) a plain line
// every `every` frames and at the end, so logs stay readable.
#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>

#include "batch_runner.h"

namespace polarctl {

// "[#########...........]  45/100 frames  2.9 fps  ETA 0:19" (`width` characters of bar).
std::string progress_bar(const BatchProgress &p, int width = 30);
// "45/100 frames, 2.9 fps, ETA 0:19".
std::string progress_line(const BatchProgress &p);
// "0:19", "12:05", "2:03:04"; "-" for an unknown time.
std::string duration_text(double seconds);

class ProgressReporter {
public:
  ProgressReporter(std::ostream &out, bool terminal, std::uint64_t every)
      : out_(out), terminal_(terminal), every_(every ? every : 1) {}
  void update(const BatchProgress &p);
  void finish(); // ends the bar's line

private:
  std::ostream &out_;
  bool terminal_;
  std::uint64_t every_;
  bool drawn_ = false;
  BatchProgress last_{};
  std::chrono::steady_clock::time_point last_draw_{};
};

} // namespace polarctl
