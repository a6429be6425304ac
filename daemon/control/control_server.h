#pragma once
// The control socket of polard: a ZeroMQ ROUTER answering polar.v1.Request with
// polar.v1.Reply (proto/control.proto, framing and limits in proto/README.md §4).
//
// The server checks everything about a request's shape — framing, size, protobuf,
// body set, and the checks of control/request_checks.h — and answers each malformed
// request with an Error that names the problem; the daemon's ControlHandler decides what
// the request means (feature allow-list, value ranges, camera state).
//
// Thread model: the server owns one thread that owns the socket. It polls the socket and
// the reply mailbox's eventfd with a short timeout and calls the handler, always on that
// thread, one call at a time. Every request except status is answered through a
// Completion that the handler may call at once, or later from any thread (e.g. the
// pipeline completing a snapshot with the next frame); the server thread then sends the
// reply. Pending requests are bounded (BUSY beyond the limit) and answered with TIMEOUT at
// their deadline, so a slow handler never stalls other clients. Destroying the server
// stops the thread promptly; completions that outlive it are ignored.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include <zmq.hpp>

#include "config/daemon_config.h"
#include "control/completion.h"
#include "control/control_handler.h"
#include "core/status.h"

namespace polar::control {

struct ControlServerOptions {
  int max_pending_snapshots = 4;  // more concurrent snapshots are answered BUSY
  int max_pending_requests = 16;  // likewise for get/set feature and reload
  std::chrono::milliseconds request_timeout{4000}; // get/set/reload answered TIMEOUT after this
  std::chrono::milliseconds default_snapshot_timeout{2000};
  std::chrono::milliseconds max_snapshot_timeout{30000};
  std::chrono::milliseconds poll_interval{100}; // upper bound of one wait; wake-ups are immediate
  int reply_hwm = 16; // replies queued per client that does not read before ZeroMQ drops them
};

struct ControlServerCounters {
  std::uint64_t requests = 0;     // request messages received
  std::uint64_t errors = 0;       // answered with an Error (any code)
  std::uint64_t bad_requests = 0; // ... of which BAD_REQUEST
  std::uint64_t busy = 0;         // ... of which BUSY
  std::uint64_t timeouts = 0;     // ... of which TIMEOUT
  std::uint64_t snapshots = 0;    // snapshots served
};

class ControlServer {
public:
  // Binds a ROUTER on config.endpoint in `context` (which must outlive the server) with
  // ZMQ_MAXMSGSIZE = config.max_request_bytes and starts the server thread. `handler`
  // must outlive the server.
  static Result<std::unique_ptr<ControlServer>> start(zmq::context_t &context, const ControlConfig &config,
                                                      ControlHandler &handler, ControlServerOptions options = {});
  // Stops the thread (within one poll interval at worst) and closes the socket; pending
  // requests get no reply.
  ~ControlServer();
  ControlServer(const ControlServer &) = delete;
  ControlServer &operator=(const ControlServer &) = delete;

  // As bound: tcp://127.0.0.1:* comes back with its port.
  const std::string &endpoint() const { return endpoint_; }
  ControlServerCounters counters() const; // any thread

private:
  struct Impl;
  explicit ControlServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::string endpoint_;
  std::thread thread_;
};

} // namespace polar::control
