#include "trigger_reply.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "capture_manifest.h"
#include "daemon_target.h"
#include "recorded_frame.h" // json_string
#include "trigger_time.h"

namespace polarctl {

polar::v1::Request trigger_request(std::string_view command, const TriggerSettings &settings) {
  polar::v1::Request request = new_request(command);
  auto *t = request.mutable_trigger();
  t->set_trigger_id(settings.trigger_id);
  t->set_at_host_ns(settings.at_host_ns);
  t->set_timeout_ms(std::uint32_t(std::clamp<long long>(settings.timeout.count(), 1, 30000)));
  t->set_header_only(settings.header_only);
  for (const auto kind : settings.planes)
    t->add_planes(kind);
  return request;
}

std::chrono::milliseconds trigger_reply_wait(const TriggerSettings &settings, std::uint64_t now_ns,
                                             std::chrono::milliseconds transfer) {
  const std::uint64_t lead_ns = settings.at_host_ns > now_ns ? settings.at_host_ns - now_ns : 0;
  return std::chrono::milliseconds(long(lead_ns / 1'000'000)) +
         std::min(settings.timeout, std::chrono::milliseconds(30000)) + transfer;
}

std::string trigger_line(const polar::v1::FrameHeader &h) {
  const auto &t = h.trigger();
  std::ostringstream line;
  line << "trigger " << t.trigger_id() << " -> frame " << h.frame_id() << " (camera " << h.camera_serial()
       << ", timestamp " << h.timestamp_ns() << " ns";
  const auto c = captured_camera(h, "", "");
  if (c.device_time)
    line << ", device time " << c.device_time->host_ns << " ns +- " << c.device_time->uncertainty_ns << " ns";
  line << ", issued " << utc_text(t.issued_ns());
  if (t.acknowledged_ns() >= t.issued_ns() && t.issued_ns() != 0) {
    char ms[32];
    std::snprintf(ms, sizeof ms, "%.1f", double(t.acknowledged_ns() - t.issued_ns()) / 1e6);
    line << ", acknowledged after " << ms << " ms";
  } else {
    line << ", not acknowledged";
  }
  line << ")";
  return line.str();
}

std::string trigger_json(const polar::v1::FrameHeader &h) {
  const auto c = captured_camera(h, "", "");
  std::ostringstream out;
  out << "{\"camera_serial\": " << json_string(c.serial) << ", \"trigger_id\": " << c.trigger_id
      << ", \"frame_id\": " << c.frame_id << ", \"timestamp_ns\": " << c.timestamp_ns
      << ", \"host_timestamp_ns\": " << c.host_timestamp_ns << ", \"device_time\": ";
  if (c.device_time)
    out << "{\"host_ns\": " << c.device_time->host_ns << ", \"uncertainty_ns\": " << c.device_time->uncertainty_ns
        << ", \"source\": " << json_string(c.device_time->source) << "}";
  else
    out << "null";
  out << ", \"scheduled_ns\": " << c.scheduled_ns << ", \"issued_ns\": " << c.issued_ns
      << ", \"acknowledged_ns\": " << c.acknowledged_ns << "}";
  return out.str();
}

std::string trigger_mismatch(const polar::v1::FrameHeader &header, std::uint64_t trigger_id) {
  if (header.trigger().trigger_id() == trigger_id)
    return "";
  return "the reply answers trigger " + std::to_string(header.trigger().trigger_id()) + ", not trigger " +
         std::to_string(trigger_id);
}

} // namespace polarctl
