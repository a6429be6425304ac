#pragma once
// /healthz: whether this polard does its job now, for load balancers and monitoring
// (200 with "ok: ..." or 503 with the reason, one line of text; docs/web.md).
#include <string>

#include "polar/v1/control.pb.h"

namespace polar::web {

struct Health {
  bool ok = false;
  std::string reason; // one line: what is wrong, or what is right ("streaming, 24.0 fps")
};

Health health_of(const v1::StatusReply &status);

} // namespace polar::web
