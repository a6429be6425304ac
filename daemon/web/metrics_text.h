#pragma once
// /metrics: a status reply in the Prometheus text exposition format (version 0.0.4), named
// by Prometheus' conventions (polard_..._total for counters, base units in the name:
// _seconds, _bytes, _celsius; a camera_serial label on every sample). docs/web.md lists
// every metric and the StatusReply field it comes from, so that /metrics and
// `polarctl status --json` always agree.
#include <string>

#include "polar/v1/control.pb.h"

namespace polar::web {

inline constexpr const char *kMetricsContentType = "text/plain; version=0.0.4; charset=utf-8";

std::string metrics_text(const v1::StatusReply &status);

} // namespace polar::web
