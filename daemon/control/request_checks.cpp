#include "control/request_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>
#include <utility>
#include <vector>

#include "publish/plane_encoding.h"

namespace polar::control {
namespace {

ControlError bad_request(std::string message, std::string field) {
  return ControlError{v1::ERROR_CODE_BAD_REQUEST, std::move(message), std::move(field)};
}

} // namespace

bool is_feature_name(const std::string &name) {
  if (name.empty() || name.size() > kMaxFeatureNameBytes)
    return false;
  auto alpha = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; };
  auto digit = [](char c) { return c >= '0' && c <= '9'; };
  if (!alpha(name[0]))
    return false;
  return std::all_of(name.begin(), name.end(), [&](char c) { return alpha(c) || digit(c); });
}

std::optional<ControlError> check_feature_name(const std::string &name, const std::string &field) {
  if (name.empty())
    return bad_request(field + " is empty; accepted: a GenICam feature name such as ExposureTime", field);
  if (name.size() > kMaxFeatureNameBytes)
    return bad_request(field + " is " + std::to_string(name.size()) + " bytes long; accepted: at most " +
                           std::to_string(kMaxFeatureNameBytes),
                       field);
  if (!is_feature_name(name))
    return bad_request(field + " '" + name +
                           "' is not a feature name; accepted: letters, digits and '_', not starting "
                           "with a digit (e.g. ExposureTime)",
                       field);
  return std::nullopt;
}

bool is_recording_name(const std::string &name) {
  auto ends_with = [&](std::string_view suffix) {
    return name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (name.empty() || name.size() > kMaxRecordingNameBytes || name.front() == '.')
    return false;
  if (!std::all_of(name.begin(), name.end(), [](char c) {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
               c == '-';
      }))
    return false;
  return ends_with(".h5") || ends_with(".hdf5");
}

std::optional<ControlError> check_start_recording(const v1::StartRecordingRequest &r) {
  const std::string field = "start_recording.name";
  if (!is_recording_name(r.name())) {
    // The value is echoed only when short and printable; the rule is what matters.
    const bool printable = r.name().size() <= 64 && std::all_of(r.name().begin(), r.name().end(), [](char c) {
                             return c >= 0x20 && c < 0x7f;
                           });
    return bad_request(field + (r.name().empty() ? std::string(" is empty") :
                                printable        ? " '" + r.name() + "' is not a recording file name"
                                                 : " is not a recording file name") +
                           "; accepted: a file name (no directory) of 1 to " + std::to_string(kMaxRecordingNameBytes) +
                           " characters A-Z a-z 0-9 . _ -, not starting with '.', ending in .h5 or .hdf5",
                       field);
  }
  if (!std::isfinite(r.max_seconds()) || r.max_seconds() < 0 || r.max_seconds() > kMaxRecordingSeconds)
    return bad_request("start_recording.max_seconds is not a number of seconds in [0, 1e7] (0: no limit)",
                       "start_recording.max_seconds");
  if (r.compression().size() > kMaxCompressionBytes)
    return bad_request("start_recording.compression is " + std::to_string(r.compression().size()) +
                           " bytes long; accepted: none, deflate[:N] or shuffle-deflate[:N]",
                       "start_recording.compression");
  return std::nullopt;
}

std::optional<ControlError> check_get_feature(const v1::GetFeatureRequest &r) {
  if (r.names_size() == 0)
    return bad_request("get_feature.names is empty; accepted: 1 to 64 feature names", "get_feature.names");
  if (std::size_t(r.names_size()) > kMaxFeatureNames)
    return bad_request("get_feature.names has " + std::to_string(r.names_size()) + " names; accepted: 1 to 64",
                       "get_feature.names");
  for (int i = 0; i < r.names_size(); ++i)
    if (auto e = check_feature_name(r.names(i), "get_feature.names[" + std::to_string(i) + "]"))
      return e;
  return std::nullopt;
}

std::optional<ControlError> check_set_feature(const v1::SetFeatureRequest &r) {
  if (auto e = check_feature_name(r.name(), "set_feature.name"))
    return e;
  const v1::FeatureValue &v = r.value();
  switch (v.value_case()) {
  case v1::FeatureValue::VALUE_NOT_SET:
    return bad_request("set_feature.value is not set; accepted: one of int_value, float_value, bool_value, "
                       "string_value",
                       "set_feature.value");
  case v1::FeatureValue::kStringValue:
    if (v.string_value().size() > kMaxStringValueBytes)
      return bad_request("set_feature.value.string_value is " + std::to_string(v.string_value().size()) +
                             " bytes long; accepted: at most " + std::to_string(kMaxStringValueBytes),
                         "set_feature.value.string_value");
    break;
  case v1::FeatureValue::kFloatValue:
    if (!std::isfinite(v.float_value()))
      return ControlError{v1::ERROR_CODE_INVALID_VALUE,
                          "set_feature.value.float_value is not a finite number; accepted: a finite value in the "
                          "feature's bounds",
                          "set_feature.value.float_value"};
    break;
  default: break;
  }
  return std::nullopt;
}

namespace {

// What a snapshot and a trigger share: the planes wanted and how long to wait for the frame.
// `request` names the request's field ("snapshot", "trigger").
template <typename FrameRequest>
std::optional<ControlError> check_frame_wait(const FrameRequest &r, const std::string &request,
                                             const SnapshotLimits &limits) {
  const auto max_ms = std::uint64_t(limits.max_timeout.count());
  if (r.timeout_ms() > max_ms)
    return bad_request(request + ".timeout_ms=" + std::to_string(r.timeout_ms()) +
                           " is too long; accepted: 0 (default " + std::to_string(limits.default_timeout.count()) +
                           ") to " + std::to_string(max_ms),
                       request + ".timeout_ms");
  std::vector<int> seen;
  for (int i = 0; i < r.planes_size(); ++i) {
    const int kind = r.planes(i);
    const std::string field = request + ".planes[" + std::to_string(i) + "]";
    if (publish::plane_kind_name(v1::PlaneKind(kind)).empty())
      return bad_request(field + "=" + std::to_string(kind) +
                             " is not a plane kind this daemon produces; accepted: RAW, INTENSITY, AOLP, DOLP, S1, S2, "
                             "VALIDITY, AOLP_SIGMA",
                         field);
    if (std::find(seen.begin(), seen.end(), kind) != seen.end())
      return bad_request(field + ": plane " + v1::PlaneKind_Name(v1::PlaneKind(kind)) +
                             " listed twice; each at most once",
                         field);
    seen.push_back(kind);
  }
  return std::nullopt;
}

} // namespace

std::optional<ControlError> check_snapshot(const v1::SnapshotRequest &r, const SnapshotLimits &limits) {
  return check_frame_wait(r, "snapshot", limits);
}

std::optional<ControlError> check_trigger(const v1::TriggerRequest &r, const SnapshotLimits &limits) {
  if (r.header_only() && r.planes_size() > 0)
    return bad_request("trigger.planes lists " + std::to_string(r.planes_size()) +
                           " planes but trigger.header_only is set; accepted: one or the other",
                       "trigger.planes");
  return check_frame_wait(r, "trigger", limits);
}

std::variant<v1::Request, RequestRefusal> parse_request(std::span<const std::uint8_t> bytes,
                                                        std::size_t max_request_bytes,
                                                        const SnapshotLimits &limits) {
  auto refuse = [](std::uint64_t id, ControlError e) { return RequestRefusal{id, std::move(e)}; };
  if (bytes.size() > max_request_bytes)
    return refuse(0, bad_request("request part of " + std::to_string(bytes.size()) + " bytes is over the limit of " +
                                     std::to_string(max_request_bytes),
                                 ""));
  if (bytes.empty())
    return refuse(0, bad_request("the Request part is empty; accepted: a polar.v1.Request", ""));
  // ParseFromArray takes an int: a part over INT_MAX bytes must have been refused above.
  v1::Request request;
  if (bytes.size() > std::size_t(std::numeric_limits<int>::max()) ||
      !request.ParseFromArray(bytes.data(), int(bytes.size())))
    return refuse(0, bad_request("the Request part (" + std::to_string(bytes.size()) +
                                     " bytes) is not a polar.v1.Request (protobuf parse failed)",
                                 ""));
  const std::uint64_t id = request.request_id();
  std::optional<ControlError> e;
  switch (request.body_case()) {
  case v1::Request::kStatus:
  case v1::Request::kReloadConfig:
  case v1::Request::kStopRecording: break;
  case v1::Request::kStartRecording: e = check_start_recording(request.start_recording()); break;
  case v1::Request::kSnapshot: e = check_snapshot(request.snapshot(), limits); break;
  case v1::Request::kTrigger: e = check_trigger(request.trigger(), limits); break;
  case v1::Request::kGetFeature: e = check_get_feature(request.get_feature()); break;
  case v1::Request::kSetFeature: e = check_set_feature(request.set_feature()); break;
  case v1::Request::BODY_NOT_SET:
  default:
    e = ControlError{v1::ERROR_CODE_UNSUPPORTED,
                     "request body is not set or is a request kind this daemon does not know; accepted: "
                     "status, snapshot, get_feature, set_feature, reload_config, start_recording, stop_recording, "
                     "trigger",
                     "body"};
  }
  if (e)
    return refuse(id, std::move(*e));
  return request;
}

} // namespace polar::control
