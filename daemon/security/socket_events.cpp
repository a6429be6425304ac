#include "security/socket_events.h"

#include <atomic>
#include <cstring>

namespace polar::security {

bool is_handshake_failure_before_key(std::uint16_t event) {
  return event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL || event == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL;
}

Status start_socket_monitor(zmq::socket_t &socket, int events, zmq::socket_t &reader, const std::string &what) {
  // A name never used before in this process: a closed socket's inproc name is freed later,
  // on libzmq's reaper thread.
  static std::atomic<std::uint64_t> next{1};
  const std::string endpoint = "inproc://polar-monitor-" + std::to_string(next.fetch_add(1));
  if (zmq_socket_monitor(socket.handle(), endpoint.c_str(), events) != 0)
    return Status::error("cannot monitor the " + what + ": " + zmq_strerror(zmq_errno()));
  try {
    reader.set(zmq::sockopt::linger, 0);
    reader.set(zmq::sockopt::rcvhwm, 0);
    reader.connect(endpoint);
  } catch (const zmq::error_t &e) {
    zmq_socket_monitor(socket.handle(), nullptr, 0);
    return Status::error("cannot read the " + what + "'s monitor: " + e.what());
  }
  return {};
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
