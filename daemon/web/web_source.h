#pragma once
// What the web endpoint reads from the daemon (the daemon implements it: service/daemon.*).
#include "polar/v1/control.pb.h"

namespace polar::web {

class WebSource {
public:
  virtual ~WebSource() = default;
  // The reply `polarctl status` gets, with StatusReply.http filled. Thread-safe; called on
  // the web thread, must not block for long (it takes the daemon's status locks only).
  virtual v1::StatusReply status() = 0;
};

} // namespace polar::web
