#include "monitor_line.h"

#include <cstdio>
#include <ctime>

namespace polarctl {
namespace {

using polar::v1::DropCounters;

struct Cause {
  const char *name;
  std::uint64_t (DropCounters::*count)() const;
};

constexpr Cause kCauses[] = {
    {"incomplete", &DropCounters::incomplete_buffers}, {"timeouts", &DropCounters::buffer_timeouts},
    {"underruns", &DropCounters::buffer_underruns},    {"errors", &DropCounters::buffer_errors},
    {"id_gaps", &DropCounters::frame_id_gaps},         {"queue_full", &DropCounters::queue_full},
    {"processing", &DropCounters::processing_errors},  {"publish", &DropCounters::publish_errors},
};

std::string printf_text(const char *format, double a, double b) {
  char text[64];
  std::snprintf(text, sizeof text, format, a, b);
  return text;
}

} // namespace

std::string monitor_line(const polar::v1::StatusReply &now, const polar::v1::StatusReply *previous,
                         const std::string &clock) {
  std::string state = polar::v1::CameraState_Name(now.state());
  if (state.starts_with("CAMERA_STATE_"))
    state = state.substr(13);
  std::string line = clock + " " + state;
  line += printf_text(" fps in %.1f out %.1f", now.fps_in(), now.fps_out());
  // Cumulative counts; "+N" marks what the daemon dropped since the previous line.
  line += " drops";
  for (const auto &c : kCauses) {
    const std::uint64_t n = (now.drops().*c.count)();
    line += std::string(" ") + c.name + "=" + std::to_string(n);
    if (previous) {
      const std::uint64_t before = (previous->drops().*c.count)();
      if (n > before)
        line += "(+" + std::to_string(n - before) + ")";
    }
  }
  line += printf_text(" latency p50 %.1f ms p99 %.1f ms", double(now.latency().p50_ns()) / 1e6,
                      double(now.latency().p99_ns()) / 1e6);
  line += " queue " + std::to_string(now.queue_depth()) + "/" + std::to_string(now.queue_capacity());
  if (!now.last_error().empty() && now.state() != polar::v1::CAMERA_STATE_STREAMING)
    line += " (" + now.last_error() + ")";
  return line;
}

std::string clock_text() {
  const std::time_t t = std::time(nullptr);
  std::tm local{};
  localtime_r(&t, &local);
  char text[16];
  std::strftime(text, sizeof text, "%H:%M:%S", &local);
  return text;
}

} // namespace polarctl
