#include "trigger_options.h"

#include <charconv>
#include <string>

#include "trigger_time.h"

namespace polarctl {

polar::Result<std::uint64_t> parse_trigger_id(std::string_view text) {
  std::uint64_t id = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string_view::npos;
  if (!digits || ec != std::errc() || end != text.data() + text.size() || id == 0)
    return polar::Status::error("--id '" + std::string(text) + "' is not an integer in [1, 18446744073709551615]");
  return id;
}

std::optional<TriggerSettings> trigger_settings(const OptionParser &p, std::chrono::milliseconds timeout) {
  TriggerSettings settings;
  settings.timeout = timeout;
  if (auto at = p.value("at")) {
    auto ns = parse_trigger_time(*at, realtime_ns());
    if (!ns.ok()) {
      p.usage_error(ns.message());
      return std::nullopt;
    }
    settings.at_host_ns = *ns;
  }
  if (auto id = p.value("id")) {
    auto n = parse_trigger_id(*id);
    if (!n.ok()) {
      p.usage_error(n.message());
      return std::nullopt;
    }
    settings.trigger_id = *n;
  } else {
    settings.trigger_id = random_trigger_id();
  }
  return settings;
}

} // namespace polarctl
