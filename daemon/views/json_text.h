#pragma once
// Protobuf messages as JSON with the .proto field names (what Python and the docs use):
// polarctl's --json output, a snapshot's metadata.json, the web view's /api/status.
#include <google/protobuf/message.h>
#include <string>

namespace polar::views {

// Pretty-printed (multi-line) unless `compact`.
std::string json_of(const google::protobuf::Message &message, bool compact = false);

} // namespace polar::views
