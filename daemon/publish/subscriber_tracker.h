#pragma once
// Who is connected to the publish socket, under which authorised key, and the cut-off of
// subscribers whose key a reload removed (proto/README.md §5).
//
// libzmq tells a PUB socket's connections only through its socket monitor: ACCEPTED and
// DISCONNECTED carry the connection's file descriptor, HANDSHAKE_SUCCEEDED carries nothing
// (4.3: value 0, endpoint = our bound address). The key of a connection is what the ZAP
// handler accepted for it, and ZAP requests carry only the peer's IP. So each accepted
// publish handshake (ZapAuthenticator::take_accepted_handshakes, in order) is paired with
// the connections from its IP that have no key yet: when as many handshakes as such
// connections are waiting and they all name one key, those connections have that key.
// Otherwise (two keys from one address at once, or a connection that left before its key
// was known) the connections' key stays unknown and every key waiting for that address is
// a candidate for them; a handshake left over once every connection of its address has a
// key makes its key a candidate of all of them (one of them may have been paired with a
// handshake not its own). A candidate that is removed cuts the connection off too, so
// revoking never depends on the pairing (other subscribers from that address reconnect
// and are let in again).
//
// The tracker thread also cuts off, at every turn (100 ms), any connection whose key or
// candidate key is not in the authenticator's current table: that covers a handshake the
// old table accepted just before a reload replaced it.
//
// Cut-off: shutdown(2) on the connection's socket, after checking that the descriptor
// still is that connection (the same socket inode), so that libzmq sees the peer
// go, closes it, and the subscriber's reconnect meets the ZAP handler's new table.
//
// Thread model: a thread of its own reads the monitor; subscribers() and
// disconnect_unauthorised() are safe from any thread.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <sys/types.h>
#include <zmq.hpp>

#include "core/status.h"
#include "security/authorized_keys.h"
#include "security/zap_authenticator.h"

namespace polar::publish {

struct ConnectedSubscriber {
  std::string peer_address; // "IP:port", "[IPv6]:port", IPC "pid P (uid U)"; empty if it could not be read
  std::string key_name;     // the authorised key's name; empty: NULL mechanism or not known
  std::optional<security::Role> role; // with key_name
};

class SubscriberTracker {
public:
  // Starts monitoring `socket`, which must not be bound yet and which no other thread may
  // use during this call. `socket` and `authenticator` (nullptr: the NULL mechanism, no
  // keys) must outlive the tracker, and no other thread may use the socket while the
  // tracker is destroyed (the destructor stops the monitor).
  static Result<std::unique_ptr<SubscriberTracker>> start(zmq::context_t &context, zmq::socket_t &socket,
                                                          security::ZapAuthenticator *authenticator);
  ~SubscriberTracker();
  SubscriberTracker(const SubscriberTracker &) = delete;
  SubscriberTracker &operator=(const SubscriberTracker &) = delete;

  // Connections now, in the order they were accepted.
  std::vector<ConnectedSubscriber> subscribers() const;
  // Cuts off every connection whose key (or one of whose candidate keys) is not in the
  // authenticator's current table, now; call after ZapAuthenticator::replace_keys (the
  // tracker thread does the same within 100 ms anyway). Returns how many were cut off.
  // Nothing with the NULL mechanism.
  std::size_t disconnect_unauthorised();
  // Connections refused before they offered a key (security/socket_events.h), since start.
  std::uint64_t handshakes_failed() const { return handshakes_failed_.load(std::memory_order_relaxed); }

private:
  struct Connection {
    int fd = -1;
    std::string peer_ip;   // as ZAP names it: the address without the port (IPC: ":uid:gid:pid")
    std::string peer;      // ConnectedSubscriber::peer_address
    std::optional<ino_t> inode; // the socket's: tells whether `fd` still is this connection
    std::string key;       // the client's Z85 public key; empty: not known (yet)
    std::string key_name;
    std::optional<security::Role> role;
    std::vector<std::string> candidates; // other keys it may have (pairing could not tell)
    bool cut_off = false;                // shut down; its DISCONNECTED is on its way
  };

  SubscriberTracker(zmq::context_t &context, zmq::socket_t &socket, security::ZapAuthenticator *authenticator);
  void run();
  void on_event(std::uint16_t event, std::uint32_t value);
  // Pairs accepted handshakes with connections (mutex_ held, as for the two below).
  void pair_handshakes(std::vector<security::AcceptedHandshake> handshakes);
  void pair_address(const std::string &ip);
  // Shuts down every connection with a key (or candidate key) not in the current table.
  std::size_t cut_unauthorised();

  zmq::socket_t &monitored_;
  security::ZapAuthenticator *authenticator_;
  zmq::socket_t events_; // the PAIR the monitor writes to; the tracker thread's
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> handshakes_failed_{0};

  mutable std::mutex mutex_;
  std::vector<Connection> connections_;                                     // in accept order
  std::unordered_map<std::string, std::deque<std::string>> waiting_keys_; // per peer IP
  std::thread thread_;
};

} // namespace polar::publish
