#include "core/log.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <mutex>
#include <sys/stat.h>
#include <unistd.h>

namespace polar {
namespace {

std::atomic<int> g_level{int(LogLevel::Info)};

// systemd sets JOURNAL_STREAM=<device>:<inode> of the stream it connected to stderr.
bool stderr_is_journal() {
  static const bool journal = [] {
    const char *env = std::getenv("JOURNAL_STREAM");
    if (!env)
      return false;
    unsigned long long dev = 0, ino = 0;
    if (std::sscanf(env, "%llu:%llu", &dev, &ino) != 2)
      return false;
    struct stat st {};
    return ::fstat(STDERR_FILENO, &st) == 0 && st.st_dev == dev && st.st_ino == ino;
  }();
  return journal;
}

int syslog_priority(LogLevel level) {
  switch (level) {
  case LogLevel::Debug: return 7;
  case LogLevel::Info: return 6;
  case LogLevel::Warning: return 4;
  case LogLevel::Error: return 3;
  }
  return 6;
}

} // namespace

std::optional<LogLevel> parse_log_level(std::string_view name) {
  for (LogLevel l : {LogLevel::Debug, LogLevel::Info, LogLevel::Warning, LogLevel::Error})
    if (name == log_level_name(l))
      return l;
  return std::nullopt;
}

std::string_view log_level_name(LogLevel level) {
  switch (level) {
  case LogLevel::Debug: return "debug";
  case LogLevel::Info: return "info";
  case LogLevel::Warning: return "warning";
  case LogLevel::Error: return "error";
  }
  return "info";
}

void set_log_level(LogLevel level) { g_level = int(level); }
LogLevel log_level() { return LogLevel(g_level.load()); }

void log(LogLevel level, std::string_view component, std::string_view message) {
  if (int(level) < g_level.load())
    return;
  std::string line;
  if (stderr_is_journal()) {
    line = "<" + std::to_string(syslog_priority(level)) + ">";
  } else {
    const auto now = std::chrono::system_clock::now();
    const std::time_t t = std::chrono::system_clock::to_time_t(now);
    const int ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char stamp[96];
    std::snprintf(stamp, sizeof stamp, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ ", tm.tm_year + 1900, tm.tm_mon + 1,
                  tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
    line = stamp;
  }
  line.append(log_level_name(level)).append(" ").append(component).append(": ").append(message).append("\n");
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

} // namespace polar
