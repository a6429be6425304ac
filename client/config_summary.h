#pragma once
// What polarctl reads from the ConfigSummary of polard's status reply.
#include <optional>
#include <string>
#include <string_view>

#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"

namespace polarctl {

// "raw, intensity, aolp" (lower case, config spelling), "none" for no planes.
std::string plane_names(const google::protobuf::RepeatedField<int> &planes);

// One kind in that spelling: "intensity", "aolp", "dolp", "s1", "s2", "raw" ([publish] planes).
std::string plane_name(polar::v1::PlaneKind kind);
// The kind that plane_name() spells `name`; nullopt for none (and for "unspecified").
std::optional<polar::v1::PlaneKind> plane_kind_named(std::string_view name);

// The value of [section] key as polard runs it; empty if the summary does not list it.
std::string config_value(const polar::v1::ConfigSummary &config, const std::string &section, const std::string &key);

} // namespace polarctl
