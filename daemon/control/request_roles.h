#pragma once
// Which role each control request needs, and the refusal a key without it receives
// (proto/README.md §5). With CURVE on, every request carries its client's public key
// (the ZAP handler's user id); the server looks it up in the CURRENT table before the
// handler is called, so a refusal never touches the camera and a key removed by a
// reload loses access at its next request.
//
//   subscribe  the publish stream only (no control request)
//   read       + status, snapshot, get_feature
//   control    + set_feature, reload_config, start_recording, stop_recording, and any
//              request kind not listed here
#include <optional>
#include <string_view>

#include "control/completion.h"
#include "polar/v1/control.pb.h"
#include "security/authorized_keys.h"

namespace polar::control {

security::Role role_needed(v1::Request::BodyCase kind);
// "status", "snapshot", "get_feature", "set_feature", "reload_config", "start_recording",
// "stop_recording" (the Request's field names), or "request" for a kind this list does not know.
std::string_view request_kind_name(v1::Request::BodyCase kind);

// nullopt when `key` (the current table's entry for `public_z85`, nullopt when the key is
// not in it) may make a request of `kind`; otherwise PERMISSION_DENIED, field "role":
//   "role read needed for snapshot; key 'alice-laptop' has role subscribe"
//   "role read needed for status; key Yne@$w-v… is no longer authorised"
std::optional<ControlError> role_refusal(v1::Request::BodyCase kind, std::string_view public_z85,
                                         const std::optional<security::AuthorizedKey> &key);

} // namespace polar::control
