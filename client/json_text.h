#pragma once
// Protobuf messages as JSON with the .proto field names (what Python and the docs use).
#include <google/protobuf/message.h>
#include <string>

namespace polarctl {

// Pretty-printed (multi-line) unless `compact`.
std::string json_of(const google::protobuf::Message &message, bool compact = false);

} // namespace polarctl
