#include "publish/subscriber_tracker.h"

#include <algorithm>
#include <netdb.h>
#include <cerrno>
#include <cstring>
#include <netinet/in.h>
#include <pthread.h>
#include <set>
#include <sys/socket.h>
#include <sys/stat.h>

#include "core/log.h"
#include "security/socket_events.h"

namespace polar::publish {
namespace {

constexpr std::uint64_t kEvents =
    ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED | security::kHandshakeFailureEvents;
// Handshakes kept per address while they cannot be paired; older ones are dropped first.
constexpr std::size_t kMaxWaitingKeysPerAddress = 256;
constexpr int kPollMs = 100;

struct SocketAddress {
  std::string zap;  // as the ZAP request names the peer
  std::string text; // for people: "IP:port", "[IPv6]:port", "pid P (uid U)" for IPC
};

// The peer as libzmq 4.3 writes it into ZAP requests (stream_engine_base.cpp,
// get_peer_address: getnameinfo NI_NUMERICHOST, and for a UNIX socket ":uid:gid:pid"
// from SO_PEERCRED), so that both sides name a connection alike.
std::optional<SocketAddress> peer_of(int fd) {
  sockaddr_storage a{};
  socklen_t n = sizeof a;
  if (::getpeername(fd, reinterpret_cast<sockaddr *>(&a), &n) != 0)
    return std::nullopt;
  char host[NI_MAXHOST] = {}, port[NI_MAXSERV] = {};
  if (::getnameinfo(reinterpret_cast<sockaddr *>(&a), n, host, sizeof host, port, sizeof port,
                    NI_NUMERICHOST | NI_NUMERICSERV) != 0)
    return SocketAddress{};
  SocketAddress out{host, host};
  if (a.ss_family == AF_INET)
    out.text = std::string(host) + ":" + port;
  else if (a.ss_family == AF_INET6)
    out.text = "[" + std::string(host) + "]:" + port;
  else if (a.ss_family == AF_UNIX) {
    ucred cred{};
    socklen_t size = sizeof cred;
    if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &size) == 0) {
      out.zap += ":" + std::to_string(cred.uid) + ":" + std::to_string(cred.gid) + ":" + std::to_string(cred.pid);
      out.text = "pid " + std::to_string(cred.pid) + " (uid " + std::to_string(cred.uid) + ")";
    }
  }
  return out;
}

// Which socket a descriptor is: sockfs numbers every socket anew (TCP and IPC alike).
std::optional<ino_t> socket_inode(int fd) {
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISSOCK(st.st_mode))
    return std::nullopt;
  return st.st_ino;
}

} // namespace

SubscriberTracker::SubscriberTracker(zmq::context_t &context, zmq::socket_t &socket,
                                     security::ZapAuthenticator *authenticator)
    : monitored_(socket), authenticator_(authenticator), events_(context, zmq::socket_type::pair) {}

Result<std::unique_ptr<SubscriberTracker>> SubscriberTracker::start(zmq::context_t &context, zmq::socket_t &socket,
                                                                    security::ZapAuthenticator *authenticator) {
  std::unique_ptr<SubscriberTracker> t(new SubscriberTracker(context, socket, authenticator));
  if (Status st = security::start_socket_monitor(socket, int(kEvents), t->events_, "PUB socket"); !st)
    return st;
  // The PAIR moves to the tracker thread here (a thread start is the barrier ZeroMQ asks for).
  t->thread_ = std::thread([raw = t.get()] { raw->run(); });
  return t;
}

SubscriberTracker::~SubscriberTracker() {
  // Stops libzmq's writes first, so none can wait for a reader that is gone.
  zmq_socket_monitor(monitored_.handle(), nullptr, 0);
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable())
    thread_.join();
}

void SubscriberTracker::run() {
  pthread_setname_np(pthread_self(), "polar-subs");
  zmq::pollitem_t item{events_.handle(), 0, ZMQ_POLLIN, 0};
  while (!stop_.load(std::memory_order_acquire)) {
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(kPollMs));
      // The handshakes first, then every event waiting: a connection's ACCEPTED is written
      // to the monitor before its ZAP request is made, so each handshake taken here finds
      // its connection among the events read after it. (The other order let a connection's
      // handshake be paired with another connection of its address whose ACCEPTED came first.)
      std::vector<security::AcceptedHandshake> handshakes;
      if (authenticator_)
        handshakes = authenticator_->take_accepted_handshakes();
      std::lock_guard lock(mutex_);
      for (;;) {
        const auto e = security::receive_socket_event(events_);
        if (!e)
          break;
        on_event(e->event, e->value);
      }
      pair_handshakes(std::move(handshakes));
      // Also what a reload's disconnect_unauthorised() could not see yet: a handshake the
      // old table accepted just before it was replaced.
      cut_unauthorised();
    } catch (const zmq::error_t &e) {
      if (e.num() == ETERM)
        return;
      if (e.num() != EINTR)
        log_warning("publish", std::string("subscriber monitor: ") + e.what());
    }
  }
}

void SubscriberTracker::on_event(std::uint16_t event, std::uint32_t value) {
  const int fd = int(value);
  if (event == ZMQ_EVENT_ACCEPTED) {
    // Read now, while the descriptor is the new connection's (it is checked again before a cut-off).
    Connection c;
    c.fd = fd;
    if (auto peer = peer_of(fd)) {
      c.peer_ip = peer->zap;
      c.peer = peer->text;
    }
    c.inode = socket_inode(fd);
    std::erase_if(connections_, [&](const Connection &x) { return x.fd == fd; });
    connections_.push_back(std::move(c));
  } else if (event == ZMQ_EVENT_DISCONNECTED) {
    auto it = std::find_if(connections_.begin(), connections_.end(), [&](const Connection &x) { return x.fd == fd; });
    if (it == connections_.end())
      return;
    const std::string ip = it->peer_ip;
    connections_.erase(it);
    pair_address(ip);
  }
  else if (security::is_handshake_failure_before_key(event))
    handshakes_failed_.fetch_add(1, std::memory_order_relaxed);
  // HANDSHAKE_SUCCEEDED names no connection; it only makes the loop take handshakes now.
}

void SubscriberTracker::pair_handshakes(std::vector<security::AcceptedHandshake> handshakes) {
  std::set<std::string> touched;
  for (auto &h : handshakes) {
    if (h.domain != security::kPublishZapDomain)
      continue;
    auto &waiting = waiting_keys_[h.peer_address];
    waiting.push_back(std::move(h.public_z85));
    if (waiting.size() > kMaxWaitingKeysPerAddress)
      waiting.pop_front();
    touched.insert(h.peer_address);
  }
  for (const auto &ip : touched)
    pair_address(ip);
}

void SubscriberTracker::pair_address(const std::string &ip) {
  auto w = waiting_keys_.find(ip);
  if (w == waiting_keys_.end())
    return;
  std::vector<Connection *> unpaired;
  for (auto &c : connections_)
    if (c.peer_ip == ip && c.key.empty())
      unpaired.push_back(&c);
  auto &waiting = w->second;
  if (unpaired.empty()) {
    // The connection of such a handshake has gone already, or another connection of this
    // address was paired with a handshake that was not its own (one that had gone, while
    // its own was still under way). Which cannot be told: each key becomes a candidate of
    // every connection of the address, so that removing it still cuts the right one off.
    for (auto &c : connections_)
      if (c.peer_ip == ip)
        for (const auto &k : waiting)
          if (k != c.key && std::find(c.candidates.begin(), c.candidates.end(), k) == c.candidates.end())
            c.candidates.push_back(k);
    waiting_keys_.erase(w);
    return;
  }
  const bool one_key = std::all_of(waiting.begin(), waiting.end(), [&](const std::string &k) { return k == waiting.front(); });
  if (one_key && waiting.size() == unpaired.size()) {
    const auto entry = authenticator_->lookup(waiting.front());
    for (Connection *c : unpaired) {
      c->key = waiting.front();
      if (entry) {
        c->key_name = entry->name;
        c->role = entry->role;
      }
    }
    waiting_keys_.erase(w);
    return;
  }
  // Not paired yet (a handshake still under way, or refused and about to disconnect), or
  // not to be paired: every waiting key may be any of these connections'.
  std::vector<std::string> candidates(waiting.begin(), waiting.end());
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  for (Connection *c : unpaired)
    for (const auto &k : candidates)
      if (std::find(c->candidates.begin(), c->candidates.end(), k) == c->candidates.end())
        c->candidates.push_back(k);
}

std::vector<ConnectedSubscriber> SubscriberTracker::subscribers() const {
  std::lock_guard lock(mutex_);
  std::vector<ConnectedSubscriber> out;
  out.reserve(connections_.size());
  for (const auto &c : connections_) {
    ConnectedSubscriber s{c.peer, c.key_name, c.role};
    // A reload may have renamed the key or changed its role; a removed key keeps its old name.
    if (authenticator_ && !c.key.empty())
      if (const auto entry = authenticator_->lookup(c.key)) {
        s.key_name = entry->name;
        s.role = entry->role;
      }
    out.push_back(std::move(s));
  }
  return out;
}

std::size_t SubscriberTracker::disconnect_unauthorised() {
  std::lock_guard lock(mutex_);
  return cut_unauthorised();
}

std::size_t SubscriberTracker::cut_unauthorised() {
  if (!authenticator_)
    return 0;
  std::size_t cut = 0;
  for (auto &c : connections_) {
    if (c.cut_off)
      continue;
    std::vector<std::string> keys = c.candidates;
    if (!c.key.empty())
      keys.insert(keys.begin(), c.key);
    const auto removed = std::find_if(keys.begin(), keys.end(),
                                      [&](const std::string &k) { return !authenticator_->lookup(k); });
    if (removed == keys.end())
      continue;
    // The descriptor may already be another socket's if libzmq closed this connection and
    // its DISCONNECTED is not read yet: only the same socket is this connection.
    if (!c.inode || socket_inode(c.fd) != c.inode)
      continue;
    if (::shutdown(c.fd, SHUT_RDWR) != 0) {
      log_warning("publish", "cannot cut off subscriber " + c.peer + ": " + std::strerror(errno));
      continue;
    }
    c.cut_off = true;
    log_info("publish", "cut off subscriber " + c.peer + (c.key_name.empty() ? "" : " ('" + c.key_name + "')") +
                            ": " +
                            (c.key.empty() || *removed != c.key ? "a key it may have (" + removed->substr(0, 8) + "\u2026)"
                                                                : "its key " + removed->substr(0, 8) + "\u2026") +
                            " is no longer authorised");
    ++cut;
  }
  return cut;
}

} // namespace polar::publish
