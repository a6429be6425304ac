#pragma once
// polard's log: one line per event to stderr. Under systemd (JOURNAL_STREAM names our
// stderr) each line carries its syslog priority as a "<N>" prefix for the journal and no
// timestamp (the journal adds one); on a terminal it starts with a UTC timestamp.
// Lines from several threads never interleave. Nothing here is called per frame.
#include <optional>
#include <string>
#include <string_view>

namespace polar {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

std::optional<LogLevel> parse_log_level(std::string_view name);
std::string_view log_level_name(LogLevel level);

void set_log_level(LogLevel level);
LogLevel log_level();

void log(LogLevel level, std::string_view component, std::string_view message);

inline void log_debug(std::string_view component, std::string_view m) { log(LogLevel::Debug, component, m); }
inline void log_info(std::string_view component, std::string_view m) { log(LogLevel::Info, component, m); }
inline void log_warning(std::string_view component, std::string_view m) { log(LogLevel::Warning, component, m); }
inline void log_error(std::string_view component, std::string_view m) { log(LogLevel::Error, component, m); }

} // namespace polar
