#pragma once
// The control socket of polard: a ZeroMQ ROUTER answering polar.v1.Request with
// polar.v1.Reply (proto/control.proto, framing and limits in proto/README.md §4).
//
// The server checks everything about a request's shape — framing, size, protobuf,
// body set, names and value shapes, limits — and answers each malformed request with an
// Error that names the problem; the daemon's ControlHandler decides what the request
// means (feature allow-list, value ranges, camera state).
//
// Thread model: the server owns one thread that owns the socket. It polls the socket and
// an eventfd with a short timeout and calls the handler, always on that thread, one call
// at a time. Every request except status is answered through a Completion that the
// handler may call at once, or later from any thread (e.g. the pipeline completing a
// snapshot with the next frame); the server thread then sends the reply. Pending
// requests are bounded (BUSY beyond the limit) and answered with TIMEOUT at their
// deadline, so a slow handler never stalls other clients. Destroying the server stops
// the thread promptly; completions that outlive it are ignored.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <zmq.hpp>

#include "config/daemon_config.h"
#include "core/status.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "publish/plane_encoding.h"

namespace polar::publish {

// A failed request: the Error a client receives.
struct ControlError {
  v1::ErrorCode code = v1::ERROR_CODE_INTERNAL;
  std::string message; // names the bad field/value and what is accepted
  std::string field;   // request field, feature name or config key, if any
};

template <typename T> using ControlResult = std::variant<T, ControlError>;

// What the daemon hands over for a snapshot: the next complete full-resolution frame.
// The server encodes the requested planes (RAW as U16 sensor codes, the others F32,
// without copies) and fills header.planes, header.sequence (snapshots served, 1, 2, ...)
// and header.decimation.
struct SnapshotFrame {
  v1::FrameHeader header; // as for publishing: identity, ids, timestamps, roi, phase, ...
  PlaneSource source;     // raw must be set when RAW is requested (it is by default)
};

namespace detail {
class ReplyMailbox;
}

// The answer to one pending request. Move-only; call it once with the reply or an error
// (later calls are ignored). Destroying it unanswered answers INTERNAL, so a request can
// never be forgotten. Thread-safe: may be called from any thread, also from inside the
// handler call that received it, and also after the server is gone (then it does nothing).
template <typename T> class Completion {
public:
  Completion(Completion &&other) noexcept;
  Completion &operator=(Completion &&other) noexcept;
  Completion(const Completion &) = delete;
  Completion &operator=(const Completion &) = delete;
  ~Completion();

  void operator()(ControlResult<T> result);
  // True once answering is pointless: the deadline passed (the client got TIMEOUT) or the
  // server stopped. A handler that queues completions (snapshots) may drop expired ones.
  bool expired() const;
  std::chrono::steady_clock::time_point deadline() const { return deadline_; }
  // The planes a snapshot asked for, validated, in order (empty for other requests).
  const std::vector<v1::PlaneKind> &snapshot_planes() const { return snapshot_planes_; }

private:
  friend class ControlServer;
  Completion(std::shared_ptr<detail::ReplyMailbox> mailbox, std::uint64_t token,
             std::chrono::steady_clock::time_point deadline, std::vector<v1::PlaneKind> snapshot_planes = {});

  std::shared_ptr<detail::ReplyMailbox> mailbox_; // null once answered or moved from
  std::uint64_t token_ = 0;
  std::chrono::steady_clock::time_point deadline_;
  std::vector<v1::PlaneKind> snapshot_planes_;
};

extern template class Completion<v1::GetFeatureReply>;
extern template class Completion<v1::SetFeatureReply>;
extern template class Completion<v1::ReloadConfigReply>;
extern template class Completion<SnapshotFrame>;

// The daemon side of the control socket. All methods are called on the server thread, one
// at a time, after the request passed the shape checks below. They must return promptly
// (no camera I/O that can block for long, no waiting for frames): status() answers from
// counters; the others either answer at once through the Completion or keep it and
// answer later from the thread that has the result. Exceptions are answered as INTERNAL.
class ControlHandler {
public:
  virtual ~ControlHandler() = default;

  virtual v1::StatusReply status() = 0;
  // names: 1..64 GenICam identifiers of <= 256 bytes each (checked). The allow-list is the
  // handler's: an unknown name fails the whole request with UNKNOWN_FEATURE.
  virtual void get_features(const v1::GetFeatureRequest &request, Completion<v1::GetFeatureReply> done) = 0;
  // name: an identifier; value: set, string <= 4096 bytes, floats finite (checked).
  virtual void set_feature(const v1::SetFeatureRequest &request, Completion<v1::SetFeatureReply> done) = 0;
  virtual void reload_config(const v1::ReloadConfigRequest &request, Completion<v1::ReloadConfigReply> done) = 0;
  // Complete with the next complete frame after this call. done.snapshot_planes() says
  // which planes the client wants; the request's timeout is done.deadline().
  virtual void snapshot(Completion<SnapshotFrame> done) = 0;
};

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

} // namespace polar::publish
