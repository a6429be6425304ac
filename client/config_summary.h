#pragma once
// What polarctl reads from the ConfigSummary of polard's status reply.
#include <string>

#include "polar/v1/control.pb.h"

namespace polarctl {

// "raw, intensity, aolp" (lower case, config spelling), "none" for no planes.
std::string plane_names(const google::protobuf::RepeatedField<int> &planes);

// The value of [section] key as polard runs it; empty if the summary does not list it.
std::string config_value(const polar::v1::ConfigSummary &config, const std::string &section, const std::string &key);

} // namespace polarctl
