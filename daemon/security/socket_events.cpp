#include "security/socket_events.h"

#include <atomic>
#include <cstring>

namespace polar::security {

bool is_handshake_failure_before_key(std::uint16_t event) {
  return event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL || event == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL;
}

std::string unique_monitor_endpoint(const std::string &what) {
  // A name never used before in this process: a closed socket's inproc name is freed later,
  // on libzmq's reaper thread.
  static std::atomic<std::uint64_t> next{1};
  return "inproc://polar-monitor-" + what + "-" + std::to_string(next.fetch_add(1));
}

std::optional<SocketEvent> receive_socket_event(zmq::socket_t &monitor) {
  for (;;) {
    zmq::message_t head, endpoint;
    if (!monitor.recv(head, zmq::recv_flags::dontwait))
      return std::nullopt;
    if (head.more())
      (void)monitor.recv(endpoint, zmq::recv_flags::none); // the second part follows at once
    // The first part: a 16-bit event and a 32-bit value, in host order (zmq_socket_monitor(3)).
    if (head.size() < 6)
      continue;
    SocketEvent e;
    std::memcpy(&e.event, head.data(), sizeof e.event);
    std::memcpy(&e.value, static_cast<const char *>(head.data()) + sizeof e.event, sizeof e.value);
    return e;
  }
}

} // namespace polar::security
