#pragma once
// --at TIME and --id N of polarctl trigger and snapshot --trigger, read into TriggerSettings.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string_view>

#include "core/status.h"
#include "option_parser.h"
#include "trigger_reply.h"

namespace polarctl {

// --id N: digits, 1 to 2^64-1.
polar::Result<std::uint64_t> parse_trigger_id(std::string_view text);

// The parsed --at (parse_trigger_time(), against now; absent: 0, at once) and --id (absent:
// random_trigger_id()), with `timeout` as the trigger's timeout. A bad value is a usage error
// (printed; nullopt: the command exits 2).
std::optional<TriggerSettings> trigger_settings(const OptionParser &parser, std::chrono::milliseconds timeout);

} // namespace polarctl
