#include "control/request_roles.h"

#include <string>

namespace polar::control {

security::Role role_needed(v1::Request::BodyCase kind) {
  switch (kind) {
  case v1::Request::kStatus:
  case v1::Request::kSnapshot:
  case v1::Request::kGetFeature:
    return security::Role::Read;
  case v1::Request::kSetFeature:
  case v1::Request::kReloadConfig:
  case v1::Request::kStartRecording: // writes files on the daemon's disk
  case v1::Request::kStopRecording:
  case v1::Request::kTrigger: // makes the camera take a frame
  default: // a kind added later changes something until it is listed above
    return security::Role::Control;
  }
}

std::string_view request_kind_name(v1::Request::BodyCase kind) {
  switch (kind) {
  case v1::Request::kStatus: return "status";
  case v1::Request::kSnapshot: return "snapshot";
  case v1::Request::kGetFeature: return "get_feature";
  case v1::Request::kSetFeature: return "set_feature";
  case v1::Request::kReloadConfig: return "reload_config";
  case v1::Request::kStartRecording: return "start_recording";
  case v1::Request::kStopRecording: return "stop_recording";
  case v1::Request::kTrigger: return "trigger";
  default: return "request";
  }
}

std::optional<ControlError> role_refusal(v1::Request::BodyCase kind, std::string_view public_z85,
                                         const std::optional<security::AuthorizedKey> &key) {
  const security::Role needed = role_needed(kind);
  if (key && security::role_includes(key->role, needed))
    return std::nullopt;
  std::string message = "role " + std::string(security::role_name(needed)) + " needed for " +
                        std::string(request_kind_name(kind)) + "; key ";
  if (key)
    message += "'" + key->name + "' has role " + std::string(security::role_name(key->role));
  else // its name went with the table entry: the start of the key is what the client can recognise
    message += std::string(public_z85.substr(0, 8)) + "\u2026 is no longer authorised";
  return ControlError{v1::ERROR_CODE_PERMISSION_DENIED, std::move(message), "role"};
}

} // namespace polar::control
