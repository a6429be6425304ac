#pragma once
// A TriggerRequest and what polarctl prints of its answer (a SnapshotReply whose
// header.trigger names the trigger): polarctl trigger's line and --json object, and the line
// of snapshot --trigger. Pure, so that the formats have unit tests.
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"

namespace polarctl {

struct TriggerSettings {
  std::uint64_t trigger_id = 0;
  std::uint64_t at_host_ns = 0; // 0: at once
  std::chrono::milliseconds timeout{5000}; // from at_host_ns; capped at polard's 30000
  bool header_only = false;
  std::vector<polar::v1::PlaneKind> planes; // empty: polard's default (as SnapshotRequest.planes)
};

// new_request(command) carrying TriggerRequest `settings` (planes: settings.planes, empty for
// polard's default).
polar::v1::Request trigger_request(std::string_view command, const TriggerSettings &settings);

// How long to wait for the answer: until at_host_ns (from `now_ns`), the trigger's timeout,
// then `transfer` for the reply to arrive (a full frame's planes are ~100 MB).
std::chrono::milliseconds trigger_reply_wait(const TriggerSettings &settings, std::uint64_t now_ns,
                                             std::chrono::milliseconds transfer);

// "trigger 7 -> frame 123 (camera S, timestamp 1734500000123456789 ns, issued
// 2026-12-18T11:54:07.123456789Z, acknowledged after 0.6 ms)": the fields in this order,
// "timestamp" the device timestamp (header.timestamp_ns), "acknowledged after" the camera's
// acknowledgement of TriggerSoftware after polard sent it; ", device time H ns +- U ns" follows
// the timestamp when the daemon's clock mapping holds.
std::string trigger_line(const polar::v1::FrameHeader &header);

// One JSON object on one line: camera_serial, trigger_id, frame_id, timestamp_ns,
// host_timestamp_ns, device_time {host_ns, uncertainty_ns, source} or null, scheduled_ns,
// issued_ns, acknowledged_ns (integers as exact JSON numbers).
std::string trigger_json(const polar::v1::FrameHeader &header);

// The trigger the reply says it answers differs from the one sent: a message, else "".
std::string trigger_mismatch(const polar::v1::FrameHeader &header, std::uint64_t trigger_id);

} // namespace polarctl
