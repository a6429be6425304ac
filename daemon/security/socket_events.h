#pragma once
// libzmq's socket monitor (zmq_socket_monitor) as its reader sees it, and the handshakes a
// server socket refuses before any key is offered: a client without CURVE meeting a CURVE
// server (ZeroMQ's NULL mechanism: a mechanism mismatch), the reverse, or a broken
// greeting. libzmq asks the ZAP handler nothing for those, so only the monitor sees them.
#include <cstdint>
#include <optional>
#include <string>

#include <zmq.hpp>

namespace polar::security {

struct SocketEvent {
  std::uint16_t event = 0; // ZMQ_EVENT_*
  std::uint32_t value = 0; // a descriptor, an errno or a protocol error code, by event
};

// The events of handshakes refused before a key: monitor them to count those refusals.
inline constexpr int kHandshakeFailureEvents = ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL;
bool is_handshake_failure_before_key(std::uint16_t event);

// An inproc endpoint no other monitor in this process uses: "inproc://polar-monitor-<what>-N".
std::string unique_monitor_endpoint(const std::string &what);

// The next event waiting on a monitor's PAIR socket, both of its parts read; nullopt when
// none is waiting (or a malformed one was skipped). Throws what the socket throws.
std::optional<SocketEvent> receive_socket_event(zmq::socket_t &monitor);

} // namespace polar::security
