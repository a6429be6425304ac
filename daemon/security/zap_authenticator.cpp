#include "security/zap_authenticator.h"

#include <array>
#include <atomic>
#include <deque>
#include <mutex>
#include <zmq.h>

#include "core/log.h"
#include "security/denial_log.h"

namespace polar::security {
namespace {

constexpr const char *kComponent = "security";
constexpr std::string_view kZapVersion = "1.0";

std::string text_of(const zmq::message_t &frame) { return std::string(frame.data<char>(), frame.size()); }

// A key as logs name it: its first 8 Z85 characters (enough to find it in a file).
std::string short_key(std::string_view public_z85) { return std::string(public_z85.substr(0, 8)) + "…"; }

std::string with_suppressed(std::string line, std::uint64_t suppressed) {
  if (suppressed > 0)
    line += " (and " + std::to_string(suppressed) + " more in the last minute)";
  return line;
}

struct Decision {
  std::string status_code, status_text, user_id;
};

} // namespace

struct ZapAuthenticator::State {
  State(zmq::context_t &context)
      : zap(context, zmq::socket_type::rep), stop_receive(context, zmq::socket_type::pair),
        stop_send(context, zmq::socket_type::pair) {}

  zmq::socket_t zap;          // the ZAP handler's REP socket, used by the thread only
  zmq::socket_t stop_receive; // the thread's end of the stop signal
  zmq::socket_t stop_send;    // the destructor's end
  std::string stop_endpoint;

  mutable std::mutex mutex; // guards everything below
  std::shared_ptr<const AuthorizedKeys> keys;
  ZapCounters counters;
  std::deque<AcceptedHandshake> accepted;
  DenialLog denials;
};

Result<std::unique_ptr<ZapAuthenticator>> ZapAuthenticator::start(zmq::context_t &context, AuthorizedKeys keys) {
  if (!zmq_has("curve"))
    return Status::error("this libzmq was built without CURVE (zmq_has(\"curve\") is false): polard cannot "
                         "authenticate clients; install a libzmq built with libsodium");
  std::unique_ptr<ZapAuthenticator> self(new ZapAuthenticator(context, std::move(keys)));
  State &state = *self->state_;
  try {
    // Closing the handler must not wait on a reply whose handshake is gone.
    state.zap.set(zmq::sockopt::linger, 0);
    state.zap.bind(kZapEndpoint);
  } catch (const zmq::error_t &e) {
    return Status::error(std::string("cannot start the ZAP handler on ") + kZapEndpoint + ": " + e.what() +
                         (e.num() == EADDRINUSE ? " (another handler is bound in this ZeroMQ context)" : ""));
  }
  try {
    // A name never used before in this process: a closed socket's inproc name is freed
    // later, on libzmq's reaper thread.
    static std::atomic<unsigned> instances{0};
    state.stop_endpoint = "inproc://polar-zap-stop-" + std::to_string(++instances);
    state.stop_receive.bind(state.stop_endpoint);
    state.stop_send.connect(state.stop_endpoint);
  } catch (const zmq::error_t &e) {
    return Status::error(std::string("cannot start the ZAP handler's stop signal: ") + e.what());
  }
  // The thread start is the barrier that hands the sockets over.
  self->thread_ = std::thread([raw = self.get()] { raw->serve(); });
  return self;
}

ZapAuthenticator::ZapAuthenticator(zmq::context_t &context, AuthorizedKeys keys)
    : state_(std::make_unique<State>(context)) {
  state_->keys = std::make_shared<const AuthorizedKeys>(std::move(keys));
}

ZapAuthenticator::~ZapAuthenticator() {
  if (thread_.joinable()) {
    try {
      state_->stop_send.send(zmq::str_buffer("stop"), zmq::send_flags::none);
    } catch (const zmq::error_t &e) {
      log_error(kComponent, std::string("ZAP handler stop signal failed: ") + e.what());
    }
    thread_.join();
  }
  // Unbind now: closing alone frees the endpoint later, on libzmq's reaper thread, and a
  // handler started right after in this context would find it taken.
  try {
    state_->zap.unbind(kZapEndpoint);
  } catch (const zmq::error_t &) {
    // never bound (start() failed): nothing to free
  }
}

void ZapAuthenticator::serve() {
  State &state = *state_;
  while (true) {
    std::array<zmq::pollitem_t, 2> items = {{{state.zap.handle(), 0, ZMQ_POLLIN, 0},
                                             {state.stop_receive.handle(), 0, ZMQ_POLLIN, 0}}};
    try {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(-1));
    } catch (const zmq::error_t &e) {
      if (e.num() == EINTR)
        continue;
      log_error(kComponent, std::string("ZAP handler stopped: ") + e.what());
      return;
    }
    if (items[1].revents & ZMQ_POLLIN)
      return;
    if (!(items[0].revents & ZMQ_POLLIN))
      continue;
    std::vector<zmq::message_t> frames;
    try {
      while (true) {
        zmq::message_t frame;
        if (!state.zap.recv(frame, zmq::recv_flags::dontwait))
          break; // no (further) part: a REP socket gives a request whole or not at all
        const bool more = frame.more();
        frames.push_back(std::move(frame));
        if (!more)
          break;
      }
    } catch (const zmq::error_t &e) {
      log_warning(kComponent, std::string("ZAP request not read: ") + e.what());
      continue;
    }
    if (frames.empty())
      continue;
    // Decide under the lock; log and reply outside it.
    Decision decision;
    std::optional<std::string> log_line;
    {
      const std::string version = frames.size() > 0 ? text_of(frames[0]) : "";
      if (frames.size() < 6 || version != kZapVersion) {
        decision = {"500", "malformed ZAP request (expected ZAP 1.0)", ""};
        log_line = "malformed ZAP request (" + std::to_string(frames.size()) + " frames, version '" + version + "')";
      } else {
        const std::string domain = text_of(frames[2]), address = text_of(frames[3]), mechanism = text_of(frames[5]);
        const bool publish = domain == kPublishZapDomain;
        const char *socket_name = publish ? "publish" : "control";
        std::string public_z85;
        if (mechanism == "CURVE" && frames.size() == 7 && frames[6].size() == 32) {
          std::array<char, 41> z85{};
          if (zmq_z85_encode(z85.data(), frames[6].data<std::uint8_t>(), 32))
            public_z85.assign(z85.data(), kZ85KeyLength);
        }
        std::lock_guard lock(state.mutex);
        const AuthorizedKey *known = public_z85.empty() ? nullptr : state.keys->find(public_z85);
        if (known) {
          decision = {"200", "OK", public_z85};
          ++state.counters.accepted;
          if (publish) {
            if (state.accepted.size() >= kMaxPendingHandshakes)
              state.accepted.pop_front();
            state.accepted.push_back({domain, address, public_z85});
          }
        } else {
          ++(publish ? state.counters.subscribe_denied : state.counters.control_denied);
          const std::string who = public_z85.empty() ? "a " + mechanism + " client" : "key " + short_key(public_z85);
          decision = {"400", public_z85.empty() ? "mechanism " + mechanism + " not accepted: CURVE only"
                                                : "key not authorised",
                      ""};
          if (const auto suppressed = state.denials.note(socket_name + std::string(":") +
                                                             (public_z85.empty() ? address : public_z85),
                                                         DenialLog::Clock::now()))
            log_line = with_suppressed(std::string(socket_name) + " connection refused: " + who + " from " +
                                           (address.empty() ? "?" : address) + " is not among the authorised keys",
                                       *suppressed);
        }
      }
    }
    if (log_line)
      log_warning(kComponent, *log_line);
    try {
      const std::string request_id = frames.size() > 1 ? text_of(frames[1]) : "";
      state.zap.send(zmq::buffer(kZapVersion), zmq::send_flags::sndmore);
      state.zap.send(zmq::buffer(request_id), zmq::send_flags::sndmore);
      state.zap.send(zmq::buffer(decision.status_code), zmq::send_flags::sndmore);
      state.zap.send(zmq::buffer(decision.status_text), zmq::send_flags::sndmore);
      state.zap.send(zmq::buffer(decision.user_id), zmq::send_flags::sndmore);
      state.zap.send(zmq::message_t(), zmq::send_flags::none); // metadata: none
    } catch (const zmq::error_t &e) {
      log_warning(kComponent, std::string("ZAP reply not sent: ") + e.what());
    }
  }
}

void ZapAuthenticator::replace_keys(AuthorizedKeys keys) {
  auto fresh = std::make_shared<const AuthorizedKeys>(std::move(keys));
  std::lock_guard lock(state_->mutex);
  state_->keys = std::move(fresh);
}

std::optional<AuthorizedKey> ZapAuthenticator::lookup(std::string_view public_z85) const {
  std::lock_guard lock(state_->mutex);
  if (const AuthorizedKey *key = state_->keys->find(public_z85))
    return *key;
  return std::nullopt;
}

std::size_t ZapAuthenticator::key_count() const {
  std::lock_guard lock(state_->mutex);
  return state_->keys->size();
}

void ZapAuthenticator::note_request_denied(std::string_view public_z85, std::string_view request, Role needed) {
  std::optional<std::string> line;
  {
    std::lock_guard lock(state_->mutex);
    ++state_->counters.requests_denied;
    const AuthorizedKey *key = state_->keys->find(public_z85);
    if (const auto suppressed = state_->denials.note("request:" + std::string(public_z85), DenialLog::Clock::now())) {
      std::string text = "request " + std::string(request) + " refused: role " + std::string(role_name(needed)) +
                         " needed; ";
      text += key ? "key '" + key->name + "' has role " + std::string(role_name(key->role))
                  : "key " + short_key(public_z85) + " is no longer authorised";
      line = with_suppressed(std::move(text), *suppressed);
    }
  }
  if (line)
    log_warning(kComponent, *line);
}

ZapCounters ZapAuthenticator::counters() const {
  std::lock_guard lock(state_->mutex);
  return state_->counters;
}

std::vector<AcceptedHandshake> ZapAuthenticator::take_accepted_handshakes() {
  std::lock_guard lock(state_->mutex);
  std::vector<AcceptedHandshake> out(std::make_move_iterator(state_->accepted.begin()),
                                     std::make_move_iterator(state_->accepted.end()));
  state_->accepted.clear();
  return out;
}

Status make_curve_server(zmq::socket_t &socket, const CurveKeyPair &server, const char *zap_domain) {
  if (!valid_z85_key(server.secret_z85))
    return Status::error("make_curve_server: the server key pair has no valid secret key (a .key_secret file's "
                         "secret-key)");
  try {
    socket.set(zmq::sockopt::curve_server, 1);
    socket.set(zmq::sockopt::curve_secretkey, server.secret_z85);
    socket.set(zmq::sockopt::zap_domain, zap_domain);
  } catch (const zmq::error_t &e) {
    return Status::error(std::string("cannot make the socket a CURVE server (ZAP domain ") + zap_domain +
                         "): " + e.what());
  }
  return {};
}

} // namespace polar::security
