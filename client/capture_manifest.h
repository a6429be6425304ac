#pragma once
// DIR/manifest.json of a synchronised capture (polarctl snapshot --trigger with several
// daemons): the trigger every camera was given, what each camera's frame says about its time,
// how far apart those times lie, and the cameras that missed it. Pure: made from reply headers,
// written by synchronised_snapshot.cpp.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "polar/v1/frame.pb.h"

namespace polarctl {

// FrameHeader.device_time: the frame's device timestamp as host time (docs/timing.md).
struct MappedTime {
  std::uint64_t host_ns = 0;
  std::uint64_t uncertainty_ns = 0;
  std::string source; // "ARRIVAL_FIT", ...
};

// One camera that delivered the trigger's frame.
struct CapturedCamera {
  std::string serial, endpoint;
  std::string directory; // under DIR (camera_directory.h)
  std::uint64_t frame_id = 0, timestamp_ns = 0, host_timestamp_ns = 0;
  std::optional<MappedTime> device_time; // unset until the daemon's clock mapping holds
  std::uint64_t trigger_id = 0, scheduled_ns = 0, issued_ns = 0, acknowledged_ns = 0;
};

// What a reply header says (serial, frame, times, header.trigger).
CapturedCamera captured_camera(const polar::v1::FrameHeader &header, const std::string &endpoint,
                               const std::string &directory);

// One camera that did not deliver: `camera` is its serial when known, else its endpoint.
struct MissedCamera {
  std::string camera, endpoint, error;
};

// The largest |a - b| over all pairs (max - min); 0 for one value, nullopt for none.
std::optional<std::uint64_t> max_pairwise_difference(std::span<const std::uint64_t> values);

// How far apart the cameras' frames lie in time: device_time.host_ns when every camera has one
// ("device_time": comparable host times), else the raw device timestamps ("timestamp_ns": each
// camera's own clock, comparable only where the cameras share a time base, e.g. PTP).
struct TimestampSpread {
  std::string basis; // "device_time" or "timestamp_ns"
  std::optional<std::uint64_t> max_difference_ns;
};
TimestampSpread timestamp_spread(std::span<const CapturedCamera> cameras);

struct CaptureManifest {
  std::uint64_t trigger_id = 0, at_host_ns = 0;
  std::vector<CapturedCamera> cameras;
  std::vector<MissedCamera> missed;
};

// The manifest as a JSON object (pretty-printed, ends with a newline). Integers are JSON
// numbers, exact (64-bit: Python's json reads them exactly; JavaScript's Number does not):
//   trigger_id, at_host_ns, at_utc,
//   cameras: [{serial, endpoint, directory, frame_id, timestamp_ns, host_timestamp_ns,
//              device_time: {host_ns, uncertainty_ns, source} | null,
//              trigger: {trigger_id, scheduled_ns, issued_ns, acknowledged_ns}}],
//   timestamp_spread: {basis, max_difference_ns | null},   (timestamp_spread())
//   arrival_spread_ns, issued_spread_ns: max_pairwise_difference() of host_timestamp_ns and of
//              trigger.issued_ns (null without cameras),
//   missed: [{camera, endpoint, error}]
// `location_key` names CapturedCamera.directory in the object: "directory" (snapshot: DIR/<name>/)
// or "file" (record --trigger: DIR/<name>, the camera's recording).
std::string manifest_json(const CaptureManifest &manifest, std::string_view location_key = "directory");

} // namespace polarctl
