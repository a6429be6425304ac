// Control requests: the bytes of a Request part, as a client on the control socket can send
// them, through parse_request() — the step the control server runs on every request part
// after the ZeroMQ framing (control/request_checks.h). Beyond "no crash, no leak, no UB" it
// checks what the server relies on: a refusal names its problem with a real error code, and
// an accepted request's body is one the handler can take as the checks promise.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include <google/protobuf/stubs/logging.h>

#include "config/daemon_config.h"
#include "control/request_checks.h"

namespace {

using namespace polar;
using namespace polar::control;

// Small, so that inputs within libFuzzer's -max_len also reach the size cap.
constexpr std::size_t kMaxRequestBytes = 4096;
const SnapshotLimits kLimits{std::chrono::milliseconds(2000), std::chrono::milliseconds(30000)};

void require(bool condition) {
  if (!condition)
    std::abort();
}

void check_accepted(const v1::Request &r) {
  switch (r.body_case()) {
  case v1::Request::kGetFeature:
    require(r.get_feature().names_size() >= 1 && std::size_t(r.get_feature().names_size()) <= kMaxFeatureNames);
    for (const auto &name : r.get_feature().names())
      require(is_feature_name(name));
    break;
  case v1::Request::kSetFeature:
    require(is_feature_name(r.set_feature().name()));
    require(r.set_feature().value().value_case() != v1::FeatureValue::VALUE_NOT_SET);
    break;
  case v1::Request::kSnapshot:
    require(r.snapshot().timeout_ms() <= std::uint64_t(kLimits.max_timeout.count()));
    require(std::size_t(r.snapshot().planes_size()) <= known_plane_names().size()); // each kind at most once
    break;
  case v1::Request::kTrigger:
    // When it fires (at_host_ns) is the handler's to judge against its clock, not the checks'.
    require(r.trigger().timeout_ms() <= std::uint64_t(kLimits.max_timeout.count()));
    require(std::size_t(r.trigger().planes_size()) <= known_plane_names().size());
    require(!(r.trigger().header_only() && r.trigger().planes_size() > 0));
    break;
  case v1::Request::kStartRecording: {
    // The daemon joins the name to its [record] directory: it must be a file name only.
    const std::string &name = r.start_recording().name();
    require(is_recording_name(name));
    require(name.find('/') == std::string::npos && name.front() != '.');
    require(std::isfinite(r.start_recording().max_seconds()) && r.start_recording().max_seconds() >= 0);
    require(r.start_recording().compression().size() <= kMaxCompressionBytes);
    break;
  }
  case v1::Request::kStatus:
  case v1::Request::kReloadConfig:
  case v1::Request::kStopRecording: break;
  default: std::abort(); // an unknown body must have been refused
  }
}

} // namespace

// Protobuf logs every invalid UTF-8 string it parses; at thousands of inputs a second that
// drowns the fuzzer's own output.
extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  auto result = parse_request(std::span<const std::uint8_t>(data, size), kMaxRequestBytes, kLimits);
  if (auto *refusal = std::get_if<RequestRefusal>(&result)) {
    require(!refusal->error.message.empty());
    require(refusal->error.code != v1::ERROR_CODE_UNSPECIFIED && v1::ErrorCode_IsValid(refusal->error.code));
    return 0;
  }
  check_accepted(std::get<v1::Request>(result));
  return 0;
}
