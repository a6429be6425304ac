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
//
// Back-pressure (proto/README.md §4): every reply part is charged to a ReplyBudget until
// ZeroMQ frees it (control/charged_message.h). A reply that would take its client over
// reply_limits.client_bytes, or all clients over reply_limits.global_bytes, is replaced by
// a BUSY error naming the limit and what is held; a client that has filled even the room
// kept for those errors is cut off: its requests are discarded (counted, logged once) until
// it reads. ROUTER_MANDATORY makes any reply ZeroMQ cannot queue an error the server sees
// and counts, never a silent drop.
//
// CURVE (proto/README.md §5): with ControlServerOptions::security the ROUTER is a CURVE
// server in ZAP domain "polar-control" (the authenticator must already serve ZAP in the
// same context), and every request's key (its User-Id) is looked up in the authenticator's
// current table before the handler is called: a key whose role is not enough
// (control/request_roles.h) is answered PERMISSION_DENIED and counted there.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "config/daemon_config.h"
#include "control/completion.h"
#include "control/control_handler.h"
#include "control/reply_budget.h"
#include "core/status.h"
#include "security/curve_keys.h"
#include "security/zap_authenticator.h"

namespace polar::control {

struct ControlSecurity {
  security::CurveKeyPair server;                       // the server's public and secret key
  security::ZapAuthenticator *authenticator = nullptr; // must outlive the server
};

struct ControlServerOptions {
  int max_pending_snapshots = 4;  // more concurrent snapshots are answered BUSY
  int max_pending_requests = 16;  // likewise for get/set feature and reload
  std::chrono::milliseconds request_timeout{4000}; // get/set/reload answered TIMEOUT after this
  std::chrono::milliseconds default_snapshot_timeout{2000};
  std::chrono::milliseconds max_snapshot_timeout{30000};
  std::chrono::milliseconds poll_interval{100}; // upper bound of one wait; wake-ups are immediate
  // Messages ZeroMQ may queue per client (ZMQ_SNDHWM); 0: no count limit, the byte limits
  // below bound what a client that does not read can hold. A reply over it is not queued:
  // the client is cut off and counted, as for the byte limits.
  int reply_hwm = 0;
  ReplyLimits reply_limits;
  // After reply bytes held fell from at least this much to an eighth of it, free heap is
  // given back to the system (malloc_trim), so memory returns when clients leave.
  std::size_t trim_after_bytes = std::size_t(16) << 20;
  // Unset: the NULL mechanism (anyone who can connect may make any request).
  std::optional<ControlSecurity> security;
  // What a snapshot or trigger that names no planes gets: RAW (u16 codes), INTENSITY, AOLP,
  // DOLP, S1, S2, and the confidence planes the daemon computes (demosaic/confidence_planes.h).
  std::vector<v1::PlaneKind> default_snapshot_planes = {v1::PLANE_KIND_RAW, v1::PLANE_KIND_INTENSITY,
                                                        v1::PLANE_KIND_AOLP, v1::PLANE_KIND_DOLP,
                                                        v1::PLANE_KIND_S1,  v1::PLANE_KIND_S2};
};

struct ControlServerCounters {
  std::uint64_t requests = 0;     // request messages received
  std::uint64_t errors = 0;       // answered with an Error (any code)
  std::uint64_t bad_requests = 0; // ... of which BAD_REQUEST
  std::uint64_t busy = 0;         // ... of which BUSY
  std::uint64_t timeouts = 0;     // ... of which TIMEOUT
  std::uint64_t snapshots = 0;    // snapshots served
  std::uint64_t replies_refused = 0;      // replies replaced by BUSY: a reply byte limit (in busy too)
  std::uint64_t requests_discarded = 0;   // unanswered: their client was cut off
  std::uint64_t clients_cut_off = 0;      // times a client was cut off (once per episode)
  std::uint64_t replies_undeliverable = 0; // the client had gone when its reply was sent
  std::uint64_t reply_bytes_held = 0;     // reply bytes ZeroMQ holds for clients now
  std::uint64_t peak_reply_bytes_held = 0;
  std::uint64_t clients_holding = 0;      // clients with replies ZeroMQ still holds
  std::uint64_t memory_trims = 0;         // heap given back after reply bytes were released
  std::uint64_t handshakes_failed = 0;    // connections refused before a key (security/socket_events.h)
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
  // StatusReply.control as the status request fills it (any thread): for status read
  // elsewhere (the web endpoint's /metrics and /api/status).
  void fill_stats(v1::ControlStats &stats) const;

private:
  struct Impl;
  explicit ControlServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::string endpoint_;
  std::thread thread_;
};

} // namespace polar::control
