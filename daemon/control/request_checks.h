#pragma once
// The shape checks of control requests (proto/README.md §4): names, value shapes and
// limits that the server can judge without the daemon. Each returns the Error a client
// receives for the first problem found, naming the field and what is accepted, or
// nullopt. What a request means (allow-list, value ranges, camera state) is the
// handler's to decide.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>

#include "control/completion.h"
#include "polar/v1/control.pb.h"

namespace polar::control {

constexpr std::size_t kMaxFeatureNames = 64;
constexpr std::size_t kMaxFeatureNameBytes = 256;
constexpr std::size_t kMaxStringValueBytes = 4096;

// GenICam feature names are identifiers: letters, digits and '_', not starting with a
// digit, 1 to kMaxFeatureNameBytes bytes.
bool is_feature_name(const std::string &name);
// `field` is how the error names the request field, e.g. "set_feature.name".
std::optional<ControlError> check_feature_name(const std::string &name, const std::string &field);
// 1 to kMaxFeatureNames feature names.
std::optional<ControlError> check_get_feature(const v1::GetFeatureRequest &request);
// A feature name and a set value: strings of at most kMaxStringValueBytes, finite floats.
std::optional<ControlError> check_set_feature(const v1::SetFeatureRequest &request);

// A recording's file name (StartRecordingRequest.name): a name only, never a path, so the
// daemon writes nowhere but its [record] directory: 1..kMaxRecordingNameBytes bytes of
// [A-Za-z0-9._-], not starting with '.' (no "..", no hidden files), ending in ".h5" or ".hdf5".
constexpr std::size_t kMaxRecordingNameBytes = 255;
constexpr std::size_t kMaxCompressionBytes = 64;
constexpr double kMaxRecordingSeconds = 1e7; // ~115 days: a typo's bound, not a policy
bool is_recording_name(const std::string &name);
// The name above, max_seconds finite in [0, kMaxRecordingSeconds], compression at most
// kMaxCompressionBytes (its value is the daemon's to judge: recording/recording_file.h).
std::optional<ControlError> check_start_recording(const v1::StartRecordingRequest &request);

struct SnapshotLimits {
  std::chrono::milliseconds default_timeout{2000}; // what timeout_ms = 0 stands for
  std::chrono::milliseconds max_timeout{30000};
};
// timeout_ms within the limits; planes only kinds the daemon produces, each at most once.
std::optional<ControlError> check_snapshot(const v1::SnapshotRequest &request, const SnapshotLimits &limits);
// As check_snapshot, and header_only without planes. When it fires (at_host_ns against the
// clock) is the handler's to check.
std::optional<ControlError> check_trigger(const v1::TriggerRequest &request, const SnapshotLimits &limits);

// A request refused before the handler sees it: the Error the client receives, and the id
// to answer it under (0 when the bytes did not parse).
struct RequestRefusal {
  std::uint64_t request_id = 0;
  ControlError error;
};

// The Request part's bytes -> the parsed Request whose body passed its shape check, or the
// refusal: over max_request_bytes, empty, not a polar.v1.Request (all BAD_REQUEST, id 0),
// body not set or unknown (UNSUPPORTED, field "body"), or the first failing check above.
// Pure (no I/O, no state): what the server runs on every request part after the framing,
// and what fuzz/control_request_fuzz.cpp feeds arbitrary bytes.
std::variant<v1::Request, RequestRefusal> parse_request(std::span<const std::uint8_t> bytes,
                                                        std::size_t max_request_bytes,
                                                        const SnapshotLimits &limits);

} // namespace polar::control
