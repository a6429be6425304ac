#pragma once
// libzmq's socket monitor (zmq_socket_monitor) as its reader sees it, and the handshakes a
// server socket refuses before any key is offered: a client without CURVE meeting a CURVE
// server (ZeroMQ's NULL mechanism: a mechanism mismatch), the reverse, or a broken
// greeting. libzmq asks the ZAP handler nothing for those, so only the monitor sees them.
#include <cstdint>
#include <optional>
#include <string>

#include <zmq.hpp>

#include "core/status.h"

namespace polar::security {

struct SocketEvent {
  std::uint16_t event = 0; // ZMQ_EVENT_*
  std::uint32_t value = 0; // a descriptor, an errno or a protocol error code, by event
};

// The events of handshakes refused before a key: monitor them to count those refusals.
inline constexpr int kHandshakeFailureEvents = ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL;
bool is_handshake_failure_before_key(std::uint16_t event);

// Starts libzmq's monitor of `socket` for `events` and connects `reader` (a PAIR socket) to
// it, with no receive limit (libzmq's I/O thread writes events with a blocking send) and no
// linger. Call before `socket` binds, so the first connection is seen; stop the monitor
// (zmq_socket_monitor(socket, nullptr, 0)) before `reader` closes. `what` names the socket
// in errors.
Status start_socket_monitor(zmq::socket_t &socket, int events, zmq::socket_t &reader, const std::string &what);

// The next event waiting on a monitor's PAIR socket, both of its parts read; nullopt when
// none is waiting (or a malformed one was skipped). Throws what the socket throws.
std::optional<SocketEvent> receive_socket_event(zmq::socket_t &monitor);

} // namespace polar::security
