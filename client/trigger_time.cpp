#include "trigger_time.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>

namespace polarctl {

namespace {

bool all_digits(std::string_view s) {
  for (char c : s)
    if (c < '0' || c > '9')
      return false;
  return !s.empty();
}

} // namespace

polar::Result<std::uint64_t> parse_trigger_time(std::string_view text, std::uint64_t now_ns) {
  const std::string accepted = "--at '" + std::string(text) +
                               "': expected +SECONDS (0 to 10, e.g. +0.5) or a CLOCK_REALTIME time in ns since "
                               "the Unix epoch (e.g. 1734500000123456789; 0: at once)";
  if (text.starts_with('+')) {
    const std::string_view number = text.substr(1);
    const auto dot = number.find('.');
    const std::string_view whole = number.substr(0, dot);
    const std::string_view fraction = dot == std::string_view::npos ? std::string_view() : number.substr(dot + 1);
    // Digits, with an optional fraction: no sign, exponent, hex, inf or nan from strtod.
    if ((whole.empty() && fraction.empty()) || (!whole.empty() && !all_digits(whole)) ||
        (!fraction.empty() && !all_digits(fraction)) || whole.size() > 3)
      return polar::Status::error(accepted);
    double seconds = 0;
    const std::string copy(number);
    std::from_chars(copy.data(), copy.data() + copy.size(), seconds);
    if (!(seconds >= 0 && seconds <= kMaxTriggerLeadSeconds))
      return polar::Status::error("--at '" + std::string(text) + "': polard fires at most 10 s ahead (+0 to +10)");
    return now_ns + std::uint64_t(std::llround(seconds * 1e9));
  }
  if (!all_digits(text) || text.size() > 20)
    return polar::Status::error(accepted);
  std::uint64_t ns = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), ns);
  if (ec != std::errc() || end != text.data() + text.size())
    return polar::Status::error(accepted);
  if (ns != 0 && ns < 1'000'000'000'000'000'000ULL)
    return polar::Status::error("--at '" + std::string(text) +
                                "' is before 2001 as ns since the Unix epoch: seconds or ms given for ns? (+SECONDS "
                                "is relative)");
  return ns;
}

std::uint64_t realtime_ns() {
  timespec t{};
  ::clock_gettime(CLOCK_REALTIME, &t);
  return std::uint64_t(t.tv_sec) * 1'000'000'000ULL + std::uint64_t(t.tv_nsec);
}

std::uint64_t random_trigger_id() {
  std::random_device device;
  for (;;) {
    const std::uint64_t id = (std::uint64_t(device()) << 32) ^ std::uint64_t(device());
    if (id != 0)
      return id;
  }
}

std::string utc_text(std::uint64_t ns) {
  if (ns == 0)
    return "-";
  const std::time_t seconds = std::time_t(ns / 1'000'000'000ULL);
  std::tm utc{};
  ::gmtime_r(&seconds, &utc);
  char text[64];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%09lluZ", utc.tm_year + 1900, utc.tm_mon + 1,
                utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<unsigned long long>(ns % 1'000'000'000ULL));
  return text;
}

} // namespace polarctl
