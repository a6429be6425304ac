#include "control/control_server.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <exception>
#include <malloc.h>
#include <span>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <variant>
#include <vector>

#include "control/charged_message.h"
#include "control/reply_mailbox.h"
#include "control/request_checks.h"
#include "control/request_roles.h"
#include "security/socket_events.h"
#include "core/log.h"
#include "publish/plane_encoding.h"

namespace polar::control {
namespace {

using Clock = std::chrono::steady_clock;

// Envelope hops plus the Request: more parts than this cannot be a well-formed request.
constexpr std::size_t kMaxRequestParts = 16;
// Requests read per loop iteration before completions and deadlines get their turn.
constexpr int kRequestsPerIteration = 64;
// What a reply other than a snapshot is assumed to cost when a request is admitted.
constexpr std::size_t kStatusEstimateBytes = 4096;

ControlError error(v1::ErrorCode code, std::string message, std::string field = {}) {
  return ControlError{code, std::move(message), std::move(field)};
}

// One part, or nothing when none is waiting. Retries a signal's interruption, which must not
// split a multipart message into two.
bool receive_part(zmq::socket_t &socket, zmq::message_t &part) {
  for (;;) {
    try {
      return socket.recv(part, zmq::recv_flags::dontwait).has_value();
    } catch (const zmq::error_t &e) {
      if (e.num() != EINTR)
        throw;
    }
  }
}

// A routing id as the log shows it.
std::string client_name(const std::string &id) {
  static const char *hex = "0123456789abcdef";
  std::string out = "0x";
  for (unsigned char c : id) {
    out += hex[c >> 4];
    out += hex[c & 15];
  }
  return out;
}

} // namespace

struct ControlServer::Impl {
  struct Pending {
    std::vector<zmq::message_t> envelope;
    std::uint64_t request_id = 0;
    Clock::time_point deadline;
    std::chrono::milliseconds timeout{0};
    bool snapshot = false; // a snapshot or a trigger: bounded by max_pending_snapshots
    bool trigger = false;
  };

  Impl(zmq::context_t &context, ControlHandler &h, ControlServerOptions o, std::size_t max_bytes)
      : socket(context, zmq::socket_type::router), monitor(context, zmq::socket_type::pair), handler(h), options(o),
        max_request_bytes(max_bytes),
        mailbox(std::make_shared<ReplyMailbox>()), budget(std::make_shared<ReplyBudget>(o.reply_limits)) {}

  zmq::socket_t socket;
  zmq::socket_t monitor; // the ROUTER's handshake failures (security/socket_events.h)
  ControlHandler &handler;
  ControlServerOptions options;
  std::size_t max_request_bytes;
  std::shared_ptr<ReplyMailbox> mailbox;
  // Shared with every reply part ZeroMQ holds, whose free callbacks may run after the server is gone.
  std::shared_ptr<ReplyBudget> budget;
  std::atomic<bool> stop{false};

  std::atomic<std::uint64_t> n_requests{0}, n_errors{0}, n_bad{0}, n_busy{0}, n_timeouts{0}, n_snapshots{0},
      n_refused{0}, n_discarded{0}, n_cut_off{0}, n_undeliverable{0}, n_trims{0}, n_handshakes_failed{0};

  // Server thread only.
  std::uint64_t next_token = 1;
  std::unordered_map<std::uint64_t, Pending> pending;
  int pending_snapshots = 0;
  int pending_other = 0;
  std::unordered_set<std::string> cut_off;    // clients whose requests are discarded until they read
  std::size_t last_snapshot_bytes = 0;        // what the next snapshot will likely cost
  std::size_t trim_mark = 0;                  // most reply bytes held since the last trim
  std::optional<Clock::time_point> trim_again; // a second trim, for what departing clients free later

  void run();
  bool read_request();
  void handle(std::vector<zmq::message_t> &parts, bool too_many_parts);
  void dispatch(std::vector<zmq::message_t> envelope, const v1::Request &request);
  // PERMISSION_DENIED when CURVE is on and the key that sent `request_part` lacks the role.
  std::optional<ControlError> role_check(const zmq::message_t &request_part, v1::Request::BodyCase kind) const;
  template <typename T, typename Call>
  void start_async(std::vector<zmq::message_t> envelope, std::uint64_t request_id, bool snapshot,
                   Clock::time_point deadline, std::vector<v1::PlaneKind> planes, Call call,
                   std::chrono::milliseconds timeout = {}, bool trigger = false);
  void fill_control_stats(v1::ControlStats &stats) const;
  void deliver_outcomes();
  void expire(Clock::time_point now);
  void forget(std::unordered_map<std::uint64_t, Pending>::iterator it);
  // Both return whether the reply (or the BUSY that replaced it) was queued; one that was
  // not is counted as discarded or undeliverable, and not as an answer.
  bool queue_error(std::vector<zmq::message_t> envelope, std::uint64_t request_id, const ControlError &e);
  bool queue_reply(std::vector<zmq::message_t> envelope, const v1::Reply &reply,
                   const std::vector<publish::EncodedPlane> &planes = {});
  void send_error(std::vector<zmq::message_t> envelope, std::uint64_t request_id, const ControlError &e) {
    (void)queue_error(std::move(envelope), request_id, e);
  }
  void send_reply(std::vector<zmq::message_t> envelope, const v1::Reply &reply,
                  const std::vector<publish::EncodedPlane> &planes = {}) {
    (void)queue_reply(std::move(envelope), reply, planes);
  }
  // BUSY when replies already held leave no room for one of `bytes` for this client.
  std::optional<ControlError> over_reply_limit(const std::vector<zmq::message_t> &envelope, std::size_t bytes) const;
  ControlError limit_error(Admission a, const std::string &client) const;
  void discard(const std::string &client, const std::string &why);
  void give_back_memory();
  std::chrono::milliseconds wait_time(Clock::time_point now) const;
};

Result<std::unique_ptr<ControlServer>> ControlServer::start(zmq::context_t &context, const ControlConfig &config,
                                                            ControlHandler &handler, ControlServerOptions options) {
  if (config.max_request_bytes < 1)
    return Status::error("[control] max_request_bytes=" + std::to_string(config.max_request_bytes) +
                         " is not accepted; accepted: a positive number of bytes (default 65536)");
  if (options.max_pending_snapshots < 1 || options.max_pending_requests < 1 || options.reply_hwm < 0 ||
      options.reply_limits.global_bytes < 1 || options.reply_limits.client_bytes < 1 ||
      options.poll_interval.count() < 1 || options.request_timeout.count() < 1 ||
      options.default_snapshot_timeout.count() < 1 || options.max_snapshot_timeout < options.default_snapshot_timeout)
    return Status::error("control server options: limits, timeouts and poll interval must be positive");

  auto impl = std::make_unique<Impl>(context, handler, options, std::size_t(config.max_request_bytes));
  if (!impl->mailbox->valid())
    return Status::error(std::string("control server: cannot create an eventfd: ") + std::strerror(errno));
  std::string endpoint;
  try {
    impl->socket.set(zmq::sockopt::linger, 0);
    // libzmq disconnects a peer that sends a larger part (tcp/ipc; inproc is checked below).
    impl->socket.set(zmq::sockopt::maxmsgsize, std::int64_t(config.max_request_bytes));
    impl->socket.set(zmq::sockopt::sndhwm, options.reply_hwm);
    // A reply ZeroMQ cannot queue (peer gone, or past reply_hwm) is an error here, not a silent drop.
    impl->socket.set(zmq::sockopt::router_mandatory, 1);
    impl->socket.set(zmq::sockopt::rcvhwm, 64);
  } catch (const zmq::error_t &e) {
    return Status::error(std::string("control server: cannot configure the ROUTER socket: ") + e.what());
  }
  if (options.security) {
    if (!options.security->authenticator)
      return Status::error("control server: CURVE needs the ZAP authenticator, which is not running");
    // Before the bind: a connection accepted earlier would use the NULL mechanism.
    if (auto curve = security::make_curve_server(impl->socket, options.security->server, security::kControlZapDomain);
        !curve.ok())
      return Status::error("control server: " + curve.message());
  }
  // Before the bind, so that the first connection's handshake is seen.
  if (Status st = security::start_socket_monitor(impl->socket, security::kHandshakeFailureEvents, impl->monitor,
                                                  "ROUTER socket");
      !st)
    return Status::error("control server: " + st.message());
  try {
    impl->socket.bind(config.endpoint);
    endpoint = impl->socket.get(zmq::sockopt::last_endpoint);
  } catch (const zmq::error_t &e) {
    return Status::error("[control] endpoint=" + config.endpoint + ": cannot bind: " + e.what() +
                         "; accepted: a ZeroMQ endpoint such as tcp://127.0.0.1:5556 or tcp://127.0.0.1:*");
  }
  std::unique_ptr<ControlServer> server(new ControlServer(std::move(impl)));
  server->endpoint_ = std::move(endpoint);
  // The socket moves to the server thread here; starting a thread is the memory barrier
  // ZeroMQ asks for when a socket changes threads.
  server->thread_ = std::thread([raw = server->impl_.get()] { raw->run(); });
  return server;
}

ControlServer::ControlServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

ControlServer::~ControlServer() {
  impl_->stop.store(true, std::memory_order_release);
  impl_->mailbox->close(); // wakes the poller; later completions do nothing
  if (thread_.joinable())
    thread_.join();
  zmq_socket_monitor(impl_->socket.handle(), nullptr, 0); // before the monitor's reader goes
}

void ControlServer::fill_stats(v1::ControlStats &stats) const { impl_->fill_control_stats(stats); }

ControlServerCounters ControlServer::counters() const {
  ControlServerCounters c;
  c.requests = impl_->n_requests.load(std::memory_order_relaxed);
  c.errors = impl_->n_errors.load(std::memory_order_relaxed);
  c.bad_requests = impl_->n_bad.load(std::memory_order_relaxed);
  c.busy = impl_->n_busy.load(std::memory_order_relaxed);
  c.timeouts = impl_->n_timeouts.load(std::memory_order_relaxed);
  c.snapshots = impl_->n_snapshots.load(std::memory_order_relaxed);
  c.replies_refused = impl_->n_refused.load(std::memory_order_relaxed);
  c.requests_discarded = impl_->n_discarded.load(std::memory_order_relaxed);
  c.clients_cut_off = impl_->n_cut_off.load(std::memory_order_relaxed);
  c.replies_undeliverable = impl_->n_undeliverable.load(std::memory_order_relaxed);
  c.memory_trims = impl_->n_trims.load(std::memory_order_relaxed);
  c.handshakes_failed = impl_->n_handshakes_failed.load(std::memory_order_relaxed);
  const ReplyBudgetCounters b = impl_->budget->counters();
  c.reply_bytes_held = b.held_bytes;
  c.peak_reply_bytes_held = b.peak_held_bytes;
  c.clients_holding = b.clients_holding;
  return c;
}

std::chrono::milliseconds ControlServer::Impl::wait_time(Clock::time_point now) const {
  auto wait = options.poll_interval;
  for (const auto &[token, p] : pending) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(p.deadline - now);
    wait = std::min(wait, std::max(left, std::chrono::milliseconds(0)));
  }
  return wait;
}

void ControlServer::Impl::run() {
  while (!stop.load(std::memory_order_acquire)) {
    std::array<zmq::pollitem_t, 3> items = {{{socket.handle(), 0, ZMQ_POLLIN, 0},
                                              {nullptr, mailbox->fd(), ZMQ_POLLIN, 0},
                                              {monitor.handle(), 0, ZMQ_POLLIN, 0}}};
    try {
      zmq::poll(items, wait_time(Clock::now()));
    } catch (const zmq::error_t &e) {
      if (e.num() == EINTR)
        continue;
      break; // ETERM: the context is going away
    }
    if (stop.load(std::memory_order_acquire))
      break;
    try {
      if (items[0].revents & ZMQ_POLLIN)
        for (int i = 0; i < kRequestsPerIteration && read_request(); ++i) {
        }
      if (items[2].revents & ZMQ_POLLIN)
        while (const auto e = security::receive_socket_event(monitor))
          if (security::is_handshake_failure_before_key(e->event))
            n_handshakes_failed.fetch_add(1, std::memory_order_relaxed);
      deliver_outcomes();
      expire(Clock::now());
      give_back_memory();
    } catch (const zmq::error_t &e) {
      if (e.num() == ETERM)
        break;
      // Anything else concerned one message; the loop goes on with the next.
      log_warning("control", std::string("socket error: ") + e.what());
    } catch (const std::exception &e) { // e.g. bad_alloc: drop that message, keep serving
      log_warning("control", std::string("request dropped: ") + e.what());
    } catch (...) {
      log_warning("control", "request dropped: unknown exception");
    }
  }
}

// Reads one whole multipart message (parts beyond kMaxRequestParts are read and dropped).
bool ControlServer::Impl::read_request() {
  std::vector<zmq::message_t> parts;
  zmq::message_t part;
  if (!receive_part(socket, part))
    return false;
  bool more = part.more();
  parts.push_back(std::move(part));
  bool too_many = false;
  while (more) {
    zmq::message_t next;
    // The rest of a multipart message is delivered atomically with its first part.
    if (!receive_part(socket, next))
      break;
    more = next.more();
    if (parts.size() < kMaxRequestParts)
      parts.push_back(std::move(next));
    else
      too_many = true;
  }
  n_requests.fetch_add(1, std::memory_order_relaxed);
  handle(parts, too_many);
  return true;
}

void ControlServer::Impl::handle(std::vector<zmq::message_t> &parts, bool too_many_parts) {
  // parts[0] is the routing id ROUTER put in front. The envelope runs up to and including
  // the first empty part; without one (a DEALER that sends just [Request]) it is the id.
  std::size_t body = 1;
  for (std::size_t i = 1; i < parts.size(); ++i)
    if (parts[i].size() == 0) {
      body = i + 1;
      break;
    }
  std::vector<zmq::message_t> envelope;
  for (std::size_t i = 0; i < body; ++i)
    envelope.push_back(std::move(parts[i]));
  const std::size_t n_body = parts.size() - body;

  if (too_many_parts)
    return send_error(std::move(envelope), 0,
                      error(v1::ERROR_CODE_BAD_REQUEST,
                            "request message has more than " + std::to_string(kMaxRequestParts) +
                                " parts; accepted: [empty][Request] (or [Request])"));
  if (n_body != 1)
    return send_error(std::move(envelope), 0,
                      error(v1::ERROR_CODE_BAD_REQUEST,
                            "expected exactly 1 Request part after the envelope, got " + std::to_string(n_body) +
                                "; accepted: [empty][Request] (or [Request])"));
  // The byte step is pure (request_checks.h) so the fuzz target runs the same code.
  const zmq::message_t &bytes = parts[body];
  auto parsed = parse_request(std::span<const std::uint8_t>(bytes.data<std::uint8_t>(), bytes.size()),
                              max_request_bytes,
                              {options.default_snapshot_timeout, options.max_snapshot_timeout});
  if (auto *refusal = std::get_if<RequestRefusal>(&parsed))
    return send_error(std::move(envelope), refusal->request_id, refusal->error);
  const v1::Request &request = std::get<v1::Request>(parsed);
  if (auto refusal = role_check(bytes, request.body_case()))
    return send_error(std::move(envelope), request.request_id(), *refusal);
  dispatch(std::move(envelope), request);
}

std::optional<ControlError> ControlServer::Impl::role_check(const zmq::message_t &request_part,
                                                            v1::Request::BodyCase kind) const {
  if (!options.security)
    return std::nullopt;
  // The ZAP handler's user id (the client's Z85 public key) is metadata of every part the
  // client sent; ROUTER's own routing id part has none, so it is read from the Request.
  const char *user_id = zmq_msg_gets(request_part.handle(), "User-Id");
  const std::string key = user_id ? user_id : "";
  auto refusal = role_refusal(kind, key, options.security->authenticator->lookup(key));
  if (refusal)
    options.security->authenticator->note_request_denied(key, request_kind_name(kind), role_needed(kind));
  return refusal;
}

void ControlServer::Impl::dispatch(std::vector<zmq::message_t> envelope, const v1::Request &request) {
  const std::uint64_t id = request.request_id();
  const auto now = Clock::now();
  // A client whose unread replies fill its share is told so before any work is done.
  const bool snapshot_request =
      request.body_case() == v1::Request::kSnapshot || request.body_case() == v1::Request::kTrigger;
  if (auto busy = over_reply_limit(envelope, snapshot_request ? last_snapshot_bytes : kStatusEstimateBytes))
    return send_error(std::move(envelope), id, *busy);
  switch (request.body_case()) {
  case v1::Request::kStatus: {
    v1::Reply reply;
    reply.set_request_id(id);
    try {
      *reply.mutable_status() = handler.status();
      fill_control_stats(*reply.mutable_status()->mutable_control());
    } catch (const std::exception &e) {
      return send_error(std::move(envelope), id,
                        error(v1::ERROR_CODE_INTERNAL, std::string("status failed: ") + e.what()));
    } catch (...) {
      return send_error(std::move(envelope), id, error(v1::ERROR_CODE_INTERNAL, "status failed"));
    }
    return send_reply(std::move(envelope), reply);
  }
  case v1::Request::kSnapshot: {
    if (pending_snapshots >= options.max_pending_snapshots)
      return send_error(std::move(envelope), id,
                        error(v1::ERROR_CODE_BUSY, std::to_string(pending_snapshots) +
                                                       " snapshots are pending, the limit is " +
                                                       std::to_string(options.max_pending_snapshots) + "; retry later"));
    const auto &r = request.snapshot();
    const auto timeout =
        r.timeout_ms() == 0 ? options.default_snapshot_timeout : std::chrono::milliseconds(r.timeout_ms());
    std::vector<v1::PlaneKind> planes;
    for (int k : r.planes())
      planes.push_back(v1::PlaneKind(k));
    if (planes.empty())
      planes = options.default_snapshot_planes;
    return start_async<SnapshotFrame>(std::move(envelope), id, true, now + timeout, std::move(planes),
                                      [this](Completion<SnapshotFrame> c) { handler.snapshot(std::move(c)); },
                                      timeout);
  }
  case v1::Request::kTrigger: {
    if (pending_snapshots >= options.max_pending_snapshots)
      return send_error(std::move(envelope), id,
                        error(v1::ERROR_CODE_BUSY, std::to_string(pending_snapshots) +
                                                       " snapshots and triggers are pending, the limit is " +
                                                       std::to_string(options.max_pending_snapshots) + "; retry later"));
    const auto &r = request.trigger();
    const auto timeout =
        r.timeout_ms() == 0 ? options.default_snapshot_timeout : std::chrono::milliseconds(r.timeout_ms());
    // The wait for the frame runs from the time the trigger fires. The handler refuses a
    // time further ahead than it schedules; the cap only bounds what that refusal could hold.
    const auto now_real = std::uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                            std::chrono::system_clock::now().time_since_epoch())
                                            .count());
    const std::uint64_t ahead_ns = r.at_host_ns() > now_real ? r.at_host_ns() - now_real : 0;
    const auto lead = std::chrono::nanoseconds(std::int64_t(std::min<std::uint64_t>(ahead_ns, 11'000'000'000ull)));
    std::vector<v1::PlaneKind> planes;
    for (int k : r.planes())
      planes.push_back(v1::PlaneKind(k));
    if (planes.empty() && !r.header_only())
      planes = options.default_snapshot_planes;
    return start_async<SnapshotFrame>(
        std::move(envelope), id, true, now + std::chrono::duration_cast<Clock::duration>(lead) + timeout,
        std::move(planes), [&](Completion<SnapshotFrame> c) { handler.trigger(r, std::move(c)); }, timeout, true);
  }
  case v1::Request::kGetFeature:
    return start_async<v1::GetFeatureReply>(
        std::move(envelope), id, false, now + options.request_timeout, {},
        [&](Completion<v1::GetFeatureReply> c) { handler.get_features(request.get_feature(), std::move(c)); });
  case v1::Request::kSetFeature:
    return start_async<v1::SetFeatureReply>(
        std::move(envelope), id, false, now + options.request_timeout, {},
        [&](Completion<v1::SetFeatureReply> c) { handler.set_feature(request.set_feature(), std::move(c)); });
  case v1::Request::kReloadConfig:
    return start_async<v1::ReloadConfigReply>(
        std::move(envelope), id, false, now + options.request_timeout, {},
        [&](Completion<v1::ReloadConfigReply> c) { handler.reload_config(request.reload_config(), std::move(c)); });
  case v1::Request::kStartRecording:
    return start_async<v1::StartRecordingReply>(
        std::move(envelope), id, false, now + options.request_timeout, {},
        [&](Completion<v1::StartRecordingReply> c) { handler.start_recording(request.start_recording(), std::move(c)); });
  case v1::Request::kStopRecording:
    return start_async<v1::StopRecordingReply>(
        std::move(envelope), id, false, now + options.request_timeout, {},
        [&](Completion<v1::StopRecordingReply> c) { handler.stop_recording(request.stop_recording(), std::move(c)); });
  case v1::Request::BODY_NOT_SET:
  default: // parse_request refused these already
    return send_error(std::move(envelope), id, error(v1::ERROR_CODE_INTERNAL, "request body not handled", "body"));
  }
}

template <typename T, typename Call>
void ControlServer::Impl::start_async(std::vector<zmq::message_t> envelope, std::uint64_t request_id, bool snapshot,
                                      Clock::time_point deadline, std::vector<v1::PlaneKind> planes, Call call,
                                      std::chrono::milliseconds timeout, bool trigger) {
  if (!snapshot && pending_other >= options.max_pending_requests)
    return send_error(std::move(envelope), request_id,
                      error(v1::ERROR_CODE_BUSY, std::to_string(pending_other) +
                                                     " requests are pending, the limit is " +
                                                     std::to_string(options.max_pending_requests) + "; retry later"));
  const std::uint64_t token = next_token++;
  // Registered before the handler runs: it may answer from inside the call.
  pending.emplace(token, Pending{std::move(envelope), request_id, deadline, timeout, snapshot, trigger});
  ++(snapshot ? pending_snapshots : pending_other);
  std::string failure;
  try {
    call(Completion<T>(mailbox, token, deadline, std::move(planes)));
  } catch (const std::exception &e) {
    failure = e.what();
  } catch (...) {
    failure = "unknown exception";
  }
  if (!failure.empty()) {
    // The completion, destroyed while unwinding, posted INTERNAL too; that one finds the
    // request gone and is ignored.
    auto it = pending.find(token);
    if (it != pending.end()) {
      auto env = std::move(it->second.envelope);
      forget(it);
      log_warning("control", "request " + std::to_string(request_id) + ": handler failed: " + failure);
      send_error(std::move(env), request_id, error(v1::ERROR_CODE_INTERNAL, "the daemon failed: " + failure));
    }
  }
}

void ControlServer::Impl::forget(std::unordered_map<std::uint64_t, Pending>::iterator it) {
  --(it->second.snapshot ? pending_snapshots : pending_other);
  pending.erase(it);
}

void ControlServer::Impl::deliver_outcomes() {
  for (Outcome &o : mailbox->take()) {
    auto it = pending.find(o.token);
    if (it == pending.end())
      continue; // answered TIMEOUT already
    auto envelope = std::move(it->second.envelope);
    o.reply.set_request_id(it->second.request_id);
    forget(it);
    if (o.reply.has_snapshot()) {
      const std::uint64_t n = n_snapshots.fetch_add(1, std::memory_order_relaxed) + 1;
      o.reply.mutable_snapshot()->mutable_header()->set_sequence(n);
    }
    send_reply(std::move(envelope), o.reply, o.planes);
  }
}

void ControlServer::Impl::expire(Clock::time_point now) {
  for (auto it = pending.begin(); it != pending.end();) {
    if (it->second.deadline > now) {
      ++it;
      continue;
    }
    auto next = std::next(it);
    auto envelope = std::move(it->second.envelope);
    const std::uint64_t id = it->second.request_id;
    const bool snapshot = it->second.snapshot, trigger = it->second.trigger;
    const auto timeout = it->second.timeout;
    forget(it);
    ControlError e = error(v1::ERROR_CODE_TIMEOUT, "the daemon did not answer in time");
    if (snapshot) {
      try {
        e = trigger ? handler.trigger_expired(timeout) : handler.snapshot_expired(timeout);
      } catch (const std::exception &x) {
        e = error(v1::ERROR_CODE_TIMEOUT, std::string("no complete frame arrived before snapshot.timeout_ms (") +
                                              x.what() + ")");
      }
    }
    send_error(std::move(envelope), id, e);
    it = next;
  }
}

bool ControlServer::Impl::queue_error(std::vector<zmq::message_t> envelope, std::uint64_t request_id,
                                     const ControlError &e) {
  // Clients cause these at will: debug level only, so a noisy client cannot flood the log.
  log_debug("control", "request " + std::to_string(request_id) + ": " + v1::ErrorCode_Name(e.code) + ": " + e.message);
  v1::Reply reply;
  reply.set_request_id(request_id);
  auto *err = reply.mutable_error();
  err->set_code(e.code);
  err->set_message(e.message);
  err->set_field(e.field);
  return queue_reply(std::move(envelope), reply);
}

bool ControlServer::Impl::queue_reply(std::vector<zmq::message_t> envelope, const v1::Reply &reply,
                                     const std::vector<publish::EncodedPlane> &planes) {
  std::string bytes;
  if (!reply.SerializeToString(&bytes)) {
    log_warning("control", "request " + std::to_string(reply.request_id()) + ": the reply does not serialize");
    return false;
  }
  const std::string client = envelope.empty() ? std::string() : envelope.front().to_string();
  // What ZeroMQ will hold: every part (the envelope's too) with its overhead.
  std::size_t cost = bytes.size() + (envelope.size() + 1 + planes.size()) * kMessageOverheadBytes;
  for (const auto &p : planes)
    cost += p.bytes;
  const bool is_error = reply.has_error();
  if (reply.has_snapshot())
    last_snapshot_bytes = cost;
  const Admission admission = budget->admit(client, cost, is_error);
  if (admission != Admission::Accept) {
    if (is_error) {
      discard(client, "its unread replies fill even the room kept for errors");
      return false;
    }
    ControlError e = limit_error(admission, client);
    e.message = "reply of " + std::to_string(cost) + " bytes not queued: " + e.message;
    const bool queued = queue_error(std::move(envelope), reply.request_id(), e);
    if (queued)
      n_refused.fetch_add(1, std::memory_order_relaxed);
    return queued;
  }
  const ReplyCharge charge{budget, client, 0};
  auto charged = [&](std::size_t n) {
    ReplyCharge c = charge;
    c.bytes = n + kMessageOverheadBytes;
    return c;
  };
  const auto more = zmq::send_flags::sndmore | zmq::send_flags::dontwait;
  try {
    // The pipe learns that the client has read its replies from commands, which send() and
    // recv() process only now and then; reading ZMQ_EVENTS processes them now, so a client
    // that reads is not seen as further behind than it is.
    (void)socket.get(zmq::sockopt::events);
    std::vector<zmq::message_t> parts;
    parts.reserve(envelope.size() + 1 + planes.size());
    for (auto &part : envelope) {
      const std::size_t n = part.size();
      parts.push_back(charged_message(charged(n), part.to_string()));
    }
    parts.push_back(charged_message(charged(bytes.size()), std::move(bytes)));
    for (const auto &p : planes)
      parts.push_back(p.bytes == 0 ? charged_message(charged(0), std::string())
                                   : charged_message(charged(p.bytes), p.owner, p.data, p.bytes));
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const bool last = i + 1 == parts.size();
      if (!socket.send(parts[i], last ? zmq::send_flags::dontwait : more)) {
        // Only the first part can fail this way (ROUTER queues a message whole or not at
        // all): the client is reply_hwm messages behind. The parts left free their charges.
        discard(client, "it is " + std::to_string(options.reply_hwm) + " replies behind (reply_hwm)");
        return false;
      }
    }
  } catch (const zmq::error_t &e) {
    if (e.num() == ETERM)
      throw;
    if (e.num() != EHOSTUNREACH) // EHOSTUNREACH: the client left before its reply, nobody to tell
      log_warning("control", "reply to client " + client_name(client) + " not sent: " + e.what());
    n_undeliverable.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  cut_off.erase(client);
  if (is_error) {
    n_errors.fetch_add(1, std::memory_order_relaxed);
    const auto code = reply.error().code();
    if (code == v1::ERROR_CODE_BAD_REQUEST)
      n_bad.fetch_add(1, std::memory_order_relaxed);
    else if (code == v1::ERROR_CODE_BUSY)
      n_busy.fetch_add(1, std::memory_order_relaxed);
    else if (code == v1::ERROR_CODE_TIMEOUT)
      n_timeouts.fetch_add(1, std::memory_order_relaxed);
  }
  return true;
}

ControlError ControlServer::Impl::limit_error(Admission a, const std::string &client) const {
  const ReplyLimits &l = budget->limits();
  if (a == Admission::OverClient)
    return error(v1::ERROR_CODE_BUSY, "replies this client has not read hold " + std::to_string(budget->held(client)) +
                                          " bytes, the limit per client is " + std::to_string(l.client_bytes) +
                                          " bytes; read the replies, then retry");
  return error(v1::ERROR_CODE_BUSY, "replies control clients have not read hold " +
                                        std::to_string(budget->held_total()) + " bytes, the limit for all clients is " +
                                        std::to_string(l.global_bytes) + " bytes; retry later");
}

std::optional<ControlError> ControlServer::Impl::over_reply_limit(const std::vector<zmq::message_t> &envelope,
                                                                  std::size_t bytes) const {
  const std::string client = envelope.empty() ? std::string() : envelope.front().to_string();
  const Admission a = budget->admit(client, bytes, false);
  if (a == Admission::Accept)
    return std::nullopt;
  return limit_error(a, client);
}

void ControlServer::Impl::discard(const std::string &client, const std::string &why) {
  n_discarded.fetch_add(1, std::memory_order_relaxed);
  if (cut_off.insert(client).second) {
    n_cut_off.fetch_add(1, std::memory_order_relaxed);
    log_warning("control", "client " + client_name(client) + " is cut off: " + why + " (" +
                               std::to_string(budget->held(client)) +
                               " bytes held); its requests are discarded unanswered until it reads");
  }
}

void ControlServer::Impl::give_back_memory() {
  const std::size_t held = budget->held_total();
  trim_mark = std::max(trim_mark, held);
  if (!cut_off.empty())
    std::erase_if(cut_off, [&](const std::string &c) { return budget->held(c) == 0; });
  const auto now = Clock::now();
  const bool again = trim_again && now >= *trim_again;
  if (!again && (trim_mark < options.trim_after_bytes || held > trim_mark / 8))
    return;
  // glibc keeps freed heap for reuse; after a large release, hand it back. ZeroMQ frees a
  // departed client's connection state a little after its replies: trim once more later.
  ::malloc_trim(0);
  n_trims.fetch_add(1, std::memory_order_relaxed);
  trim_mark = held;
  trim_again = again ? std::nullopt : std::optional<Clock::time_point>(now + std::chrono::seconds(1));
}

void ControlServer::Impl::fill_control_stats(v1::ControlStats &stats) const {
  const ReplyBudgetCounters b = budget->counters();
  stats.set_requests(n_requests.load(std::memory_order_relaxed));
  stats.set_errors(n_errors.load(std::memory_order_relaxed));
  stats.set_busy(n_busy.load(std::memory_order_relaxed));
  stats.set_timeouts(n_timeouts.load(std::memory_order_relaxed));
  stats.set_replies_refused(n_refused.load(std::memory_order_relaxed));
  stats.set_requests_discarded(n_discarded.load(std::memory_order_relaxed));
  stats.set_clients_cut_off(n_cut_off.load(std::memory_order_relaxed));
  stats.set_replies_undeliverable(n_undeliverable.load(std::memory_order_relaxed));
  stats.set_reply_bytes_held(b.held_bytes);
  stats.set_peak_reply_bytes_held(b.peak_held_bytes);
  stats.set_clients_holding(std::uint32_t(b.clients_holding));
  stats.set_reply_bytes_limit(budget->limits().global_bytes);
  stats.set_client_reply_bytes_limit(budget->limits().client_bytes);
  stats.set_memory_trims(n_trims.load(std::memory_order_relaxed));
  stats.set_snapshots(n_snapshots.load(std::memory_order_relaxed));
}

} // namespace polar::control
