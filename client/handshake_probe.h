#pragma once
// Which mechanism a server speaks, when the handshake monitor could not say. When both
// sides see a mechanism mismatch, whichever closes first leaves the other an EPIPE or
// ECONNRESET: libzmq 4.3.4 then reports HANDSHAKE_FAILED_NO_DETAIL instead of
// ZMTP_MECHANISM_MISMATCH (in 10-75% of tries on loopback; tests/unit/client/
// curve_handshake_test.cpp). A CURVE client with the wrong server public key gets
// NO_DETAIL too. One NULL handshake tells them apart: it succeeds exactly when the server
// speaks NULL (nothing is sent; polard's refusal counters do not move — ZAP is never asked).
#include <chrono>
#include <optional>
#include <string>

#include "handshake_monitor.h"

namespace polarctl {

enum class ServerMechanism { Null, NotNull, Unknown };

// One socket of `type` (the client's own: DEALER for the control socket, SUB for the
// publish socket; libzmq refuses a pair of types that do not go together) without CURVE
// connects to `endpoint` and waits up to `timeout` for its handshake's outcome. Unknown:
// no outcome in time (or no tcp peer at all).
ServerMechanism probe_server_mechanism(const std::string &endpoint, zmq::socket_type type,
                                       std::chrono::milliseconds timeout);

// `failure` made definite, or nullopt when it says nothing about keys or mechanisms (a
// connection that broke off for another reason: polard stopping, say; the caller keeps
// waiting, libzmq reconnects). A NO_DETAIL is a mechanism mismatch when exactly one side
// speaks NULL (probed), a wrong server public key when both speak CURVE.
std::optional<HandshakeFailure> settle_failure(const HandshakeFailure &failure, const std::string &endpoint,
                                               zmq::socket_type type, bool client_uses_curve);

} // namespace polarctl
