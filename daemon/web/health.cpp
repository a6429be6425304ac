#include "web/health.h"

#include <cstdio>
#include <ctime>

namespace polar::web {
namespace {

// CLOCK_REALTIME ns as "2026-12-18T05:30:00Z" (UTC, what a log and a person can compare).
std::string utc_time(std::uint64_t ns) {
  const std::time_t t = std::time_t(ns / 1'000'000'000ull);
  std::tm tm{};
  if (ns == 0 || !gmtime_r(&t, &tm))
    return "an unknown time";
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// The reason is one line of text: an error with line breaks keeps its words on one.
std::string one_line(std::string text) {
  for (char &c : text)
    if (c == '\n' || c == '\r' || c == '\t')
      c = ' ';
  return text;
}

std::string with_error(std::string text, const std::string &last_error) {
  if (!last_error.empty())
    text += ": " + one_line(last_error);
  return text;
}

} // namespace

// The rule (docs/web.md, "/healthz"): healthy exactly while the camera streams. In trigger
// mode (StatusReply.trigger) a streaming camera waits for its trigger, which is healthy as
// well: the reason says so. Every other state is unhealthy, with why.
Health health_of(const v1::StatusReply &status) {
  const std::string camera = "camera " + status.camera().serial();
  const std::string since = utc_time(status.state_since_ns());
  Health h;
  switch (status.state()) {
  case v1::CAMERA_STATE_STREAMING: {
    char fps[64];
    std::snprintf(fps, sizeof fps, ", %.1f fps in, %.1f fps out", status.fps_in(), status.fps_out());
    h.ok = true;
    h.reason = "streaming since " + since + fps;
    if (status.trigger().waiting()) {
      const double s = status.trigger().seconds_since_frame();
      char wait[96];
      if (s < 0)
        std::snprintf(wait, sizeof wait, ", waiting for %s triggers (no frame yet)", status.trigger().mode().c_str());
      else
        std::snprintf(wait, sizeof wait, ", waiting for %s triggers (last frame %.1f s ago)",
                      status.trigger().mode().c_str(), s);
      h.reason += wait;
    }
    return h;
  }
  case v1::CAMERA_STATE_IDLE:
    h.reason = "no camera opened yet (" + camera + ")";
    break;
  case v1::CAMERA_STATE_OPENED:
    h.reason = camera + " opened but not streaming since " + since;
    break;
  case v1::CAMERA_STATE_LOST:
    // Lost without ever having delivered a frame: it was never found (or never opened).
    if (status.frames_received() == 0 && status.reconnects() == 0)
      h.reason = with_error(camera + " not opened yet, trying since " + since, status.last_error());
    else
      h.reason = with_error(camera + " lost since " + since, status.last_error());
    break;
  case v1::CAMERA_STATE_REOPENING:
    h.reason = with_error(camera + " being reopened since " + since, status.last_error());
    break;
  default:
    h.reason = camera + " in an unknown state (" + std::to_string(int(status.state())) + ")";
    break;
  }
  return h;
}

} // namespace polar::web
