#include "handshake_probe.h"

namespace polarctl {

ServerMechanism probe_server_mechanism(const std::string &endpoint, zmq::socket_type type,
                                       std::chrono::milliseconds timeout) {
  try {
    zmq::context_t context(1);
    zmq::socket_t socket(context, type);
    socket.set(zmq::sockopt::linger, 0);
    auto monitor = HandshakeMonitor::attach(context, socket);
    if (!monitor.ok())
      return ServerMechanism::Unknown;
    socket.connect(endpoint);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0)
        return ServerMechanism::Unknown;
      zmq::pollitem_t item{(*monitor)->events().handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, left) <= 0)
        continue;
      if ((*monitor)->take_failure())
        return ServerMechanism::NotNull;
      if ((*monitor)->succeeded())
        return ServerMechanism::Null;
    }
  } catch (const zmq::error_t &) {
    return ServerMechanism::Unknown;
  }
}

std::optional<HandshakeFailure> settle_failure(const HandshakeFailure &failure, const std::string &endpoint,
                                               zmq::socket_type type, bool client_uses_curve) {
  if (failure.kind != HandshakeFailure::Kind::NoDetail)
    return failure;
  const ServerMechanism server = probe_server_mechanism(endpoint, type, std::chrono::seconds(2));
  if (server == ServerMechanism::Unknown)
    return std::nullopt;
  const bool server_null = server == ServerMechanism::Null;
  if (server_null == !client_uses_curve) // both NULL: the break had another cause
    return client_uses_curve ? std::optional<HandshakeFailure>(failure) : std::nullopt;
  return HandshakeFailure{HandshakeFailure::Kind::MechanismMismatch, failure.value};
}

} // namespace polarctl
