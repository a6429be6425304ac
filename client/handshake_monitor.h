#pragma once
// Why polard refused a client socket's ZeroMQ handshake. ZeroMQ hides a refused handshake
// (it only reconnects, or stays silent), so a client would wait out its timeout; a socket
// monitor reports the handshake's end at once, and the command can say what to change.
//
// What libzmq 4.3.4 reports on the CLIENT side (tests/unit/client/handshake_monitor_test.cpp):
//   NULL client, CURVE server       HANDSHAKE_FAILED_PROTOCOL, ZMTP_MECHANISM_MISMATCH, or
//   CURVE client, NULL server       NO_DETAIL (EPIPE) when the server closed first (a race:
//                                   handshake_probe.h settles it)
//   key refused by the ZAP handler  HANDSHAKE_FAILED_AUTH, the ZAP status code (400)
//   wrong server public key         HANDSHAKE_FAILED_NO_DETAIL (EPIPE: the server cannot
//                                   open the HELLO box and closes; libzmq reconnects)
//   accepted                        HANDSHAKE_SUCCEEDED
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <zmq.hpp>

#include "core/status.h"

namespace polarctl {

struct HandshakeFailure {
  enum class Kind { Auth, MechanismMismatch, Protocol, NoDetail };
  Kind kind;
  std::uint32_t value = 0; // ZAP status (Auth), ZMQ_PROTOCOL_ERROR_* (Protocol) or errno (NoDetail)
};

// Monitors one socket's handshakes; attach before connect so the first one is seen.
// Owns the monitor's PAIR socket and stops the monitor before closing it (RAII).
class HandshakeMonitor {
public:
  // `socket` must outlive the monitor and belong to `context`.
  static polar::Result<std::unique_ptr<HandshakeMonitor>> attach(zmq::context_t &context, zmq::socket_t &socket);
  ~HandshakeMonitor();
  HandshakeMonitor(const HandshakeMonitor &) = delete;
  HandshakeMonitor &operator=(const HandshakeMonitor &) = delete;

  // Poll this for ZMQ_POLLIN beside the monitored socket.
  zmq::socket_t &events() { return pair_; }
  // Reads the events queued now (never waits); the first failure among them, if any.
  std::optional<HandshakeFailure> take_failure();
  // Whether a HANDSHAKE_SUCCEEDED was read so far.
  bool succeeded() const { return succeeded_; }

private:
  HandshakeMonitor(zmq::context_t &context, zmq::socket_t &socket);
  zmq::socket_t &monitored_;
  zmq::socket_t pair_;
  bool succeeded_ = false;
};

} // namespace polarctl
