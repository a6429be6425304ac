#pragma once
// polard's ZAP handler (ZeroMQ RFC 27, ZAP 1.0): libzmq asks it about every CURVE
// handshake on a socket with ZMQ_CURVE_SERVER in the same context. Without a handler bound
// on inproc://zeromq.zap.01, libzmq would accept every client key, so start() binds it
// before it returns, and polard calls it before any CURVE socket binds; the object must
// outlive those sockets (destroy it after closing them, before the context terminates).
//
// Policy: a key in the current table is accepted on both domains (status 200, user id =
// the client's Z85 public key, which zmq_msg_gets(msg, "User-Id") returns on each message);
// roles are checked per request by the control server, so its refusal can say why. An
// unknown key, a mechanism other than CURVE, or a malformed request is refused (400 "key
// not authorised" for an unknown key). Refusals are counted per domain and logged once per
// key and minute ("... (and N more in the last minute)").
//
// Thread model: one thread of its own serves the ZAP socket. Every public member function
// is safe from any thread at any time.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "core/status.h"
#include "security/authorized_keys.h"
#include "security/curve_keys.h"

namespace polar::security {

inline constexpr const char *kZapEndpoint = "inproc://zeromq.zap.01";
inline constexpr const char *kPublishZapDomain = "polar-publish";
inline constexpr const char *kControlZapDomain = "polar-control";

struct ZapCounters {
  std::uint64_t subscribe_denied = 0; // publish-domain handshakes refused
  std::uint64_t control_denied = 0;   // control-domain (and any other domain) handshakes refused
  std::uint64_t requests_denied = 0;  // requests refused for their key's role (note_request_denied)
  std::uint64_t accepted = 0;         // handshakes accepted, both domains
};

struct AcceptedHandshake {
  std::string domain;       // kPublishZapDomain or kControlZapDomain
  std::string peer_address; // the ZAP request's address (the peer's IP, no port)
  std::string public_z85;
};

class ZapAuthenticator {
public:
  // Binds inproc://zeromq.zap.01 in `context` and starts its thread. Fails (naming why)
  // when the endpoint is taken (another handler in this context) or libzmq has no CURVE.
  static Result<std::unique_ptr<ZapAuthenticator>> start(zmq::context_t &context, AuthorizedKeys keys);
  ~ZapAuthenticator(); // stops the thread and closes the ZAP socket
  ZapAuthenticator(const ZapAuthenticator &) = delete;
  ZapAuthenticator &operator=(const ZapAuthenticator &) = delete;

  // The table for every later handshake and lookup (reload).
  void replace_keys(AuthorizedKeys keys);
  // The key's entry in the current table.
  std::optional<AuthorizedKey> lookup(std::string_view public_z85) const;
  std::size_t key_count() const;
  // Counts (requests_denied) and logs (once per key and minute) a request refused for
  // its role; `public_z85` may be a key no longer in the table.
  void note_request_denied(std::string_view public_z85, std::string_view request, Role needed);
  ZapCounters counters() const;
  // Accepted publish-domain handshakes since the last call, in order (for the subscriber
  // list). At most kMaxPendingHandshakes are kept; older ones are dropped first.
  std::vector<AcceptedHandshake> take_accepted_handshakes();
  static constexpr std::size_t kMaxPendingHandshakes = 1024;

private:
  struct State; // the table, the counters, the denial log, the pending handshakes
  ZapAuthenticator(zmq::context_t &context, AuthorizedKeys keys);
  void serve();

  std::unique_ptr<State> state_;
  std::thread thread_;
};

// Sets ZMQ_CURVE_SERVER = 1, ZMQ_CURVE_SECRETKEY and ZMQ_ZAP_DOMAIN on `socket`, which
// must not be bound yet. `server` must hold a secret key.
Status make_curve_server(zmq::socket_t &socket, const CurveKeyPair &server, const char *zap_domain);

} // namespace polar::security
