#include "handshake_monitor.h"

#include <atomic>
#include <cstring>

namespace polarctl {
namespace {

constexpr int kEvents = ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                        ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_SUCCEEDED;

std::string unique_monitor_endpoint() {
  static std::atomic<unsigned> next{0};
  return "inproc://polarctl-handshake-monitor-" + std::to_string(next++);
}

} // namespace

HandshakeMonitor::HandshakeMonitor(zmq::context_t &context, zmq::socket_t &socket)
    : monitored_(socket), pair_(context, zmq::socket_type::pair) {}

polar::Result<std::unique_ptr<HandshakeMonitor>> HandshakeMonitor::attach(zmq::context_t &context,
                                                                          zmq::socket_t &socket) {
  const std::string endpoint = unique_monitor_endpoint();
  std::unique_ptr<HandshakeMonitor> m(new HandshakeMonitor(context, socket));
  if (zmq_socket_monitor(socket.handle(), endpoint.c_str(), kEvents) != 0)
    return polar::Status::error(std::string("cannot monitor the client socket: ") + zmq_strerror(zmq_errno()));
  try {
    m->pair_.set(zmq::sockopt::linger, 0);
    m->pair_.connect(endpoint);
  } catch (const zmq::error_t &e) {
    zmq_socket_monitor(socket.handle(), nullptr, 0);
    return polar::Status::error(std::string("cannot read the client socket's monitor: ") + e.what());
  }
  return m;
}

HandshakeMonitor::~HandshakeMonitor() {
  // Stop the monitor while its PAIR peer still exists (libzmq then closes its own end).
  zmq_socket_monitor(monitored_.handle(), nullptr, 0);
}

std::optional<HandshakeFailure> HandshakeMonitor::take_failure() {
  std::optional<HandshakeFailure> first;
  for (;;) {
    // An event is two parts: [uint16 event, uint32 value] and the endpoint.
    zmq::message_t event, address;
    if (!pair_.recv(event, zmq::recv_flags::dontwait))
      break;
    if (event.more())
      (void)pair_.recv(address, zmq::recv_flags::dontwait);
    if (event.size() < 6)
      continue;
    std::uint16_t id = 0;
    std::uint32_t value = 0;
    std::memcpy(&id, event.data(), sizeof id);
    std::memcpy(&value, static_cast<const char *>(event.data()) + 2, sizeof value);
    std::optional<HandshakeFailure> failure;
    switch (id) {
    case ZMQ_EVENT_HANDSHAKE_SUCCEEDED: succeeded_ = true; break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH: failure = HandshakeFailure{HandshakeFailure::Kind::Auth, value}; break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
      failure = HandshakeFailure{value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH
                                     ? HandshakeFailure::Kind::MechanismMismatch
                                     : HandshakeFailure::Kind::Protocol,
                                 value};
      break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
      failure = HandshakeFailure{HandshakeFailure::Kind::NoDetail, value};
      break;
    default: break;
    }
    if (failure && !first)
      first = failure;
  }
  return first;
}

} // namespace polarctl
