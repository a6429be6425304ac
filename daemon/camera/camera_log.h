#pragma once
// Where the camera code writes its log lines: a function the owner may inject (tests
// capture the lines), by default polard's log (core/log.h) under the component "camera".
// Callers keep the volume low: one line per state change or backoff step, never per frame.
#include <functional>
#include <string>

#include "core/log.h"

namespace polar::camera {

using polar::LogLevel; // so that camera::LogLevel names polard's levels too

using LogFn = std::function<void(LogLevel, const std::string &)>;

// `fn` or, when empty, polar::log(level, "camera", message).
LogFn log_or_default(LogFn fn);

} // namespace polar::camera
