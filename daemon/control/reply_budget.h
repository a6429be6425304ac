#pragma once
// How many reply bytes the control server has handed to ZeroMQ and ZeroMQ still holds,
// per client and in all, and whether the next reply may join them (proto/README.md §4,
// "Back-pressure"). Replies are charged when they are queued and released when ZeroMQ
// frees the message (control/charged_message.h), so a client that does not read holds at
// most its limit, and all clients together at most the global one; bytes come back as soon
// as a client reads or leaves. Thread-safe: ZeroMQ's I/O thread releases, the server
// thread admits and charges.
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <unordered_map>

namespace polar::control {

struct ReplyLimits {
  std::size_t global_bytes = std::size_t(96) << 20; // all clients together
  std::size_t client_bytes = std::size_t(64) << 20;  // one client (routing id)
  // Room above each limit for the small BUSY errors that say a limit was reached; a client
  // that has filled even that is cut off (its requests are discarded, counted) until it reads.
  std::size_t client_error_bytes = std::size_t(1) << 20;
  std::size_t global_error_bytes = std::size_t(8) << 20;
};

// What one queued message costs beyond its bytes: ZeroMQ's message slot in the pipe and
// the charge record. Counting it bounds the number of messages as well as their bytes.
constexpr std::size_t kMessageOverheadBytes = 256;

enum class Admission {
  Accept,     // queue the reply
  OverClient, // answer BUSY instead: the client's limit
  OverGlobal, // answer BUSY instead: the global limit
};

struct ReplyBudgetCounters {
  std::size_t held_bytes = 0;      // all clients, now
  std::size_t peak_held_bytes = 0; // since start
  std::size_t clients_holding = 0; // clients with bytes held now
  std::uint64_t charged_messages = 0;
  std::uint64_t released_messages = 0;
};

class ReplyBudget {
public:
  explicit ReplyBudget(ReplyLimits limits) : limits_(limits) {}
  ReplyBudget(const ReplyBudget &) = delete;
  ReplyBudget &operator=(const ReplyBudget &) = delete;

  const ReplyLimits &limits() const { return limits_; }

  // May a reply of `bytes` (overhead included) for `client` be queued now? Replies are held
  // to the limits; an error reply (`error`) to the limits plus their error room. A client
  // that holds nothing may always have one reply if nothing at all is held, whatever its
  // size (a snapshot larger than a limit is still served, one at a time).
  Admission admit(const std::string &client, std::size_t bytes, bool error) const;
  // Counts `bytes` as held for `client` until release() with the same figures.
  void charge(const std::string &client, std::size_t bytes);
  void release(const std::string &client, std::size_t bytes);

  std::size_t held(const std::string &client) const;
  std::size_t held_total() const;
  ReplyBudgetCounters counters() const;

private:
  ReplyLimits limits_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, std::size_t> clients_; // only clients holding bytes
  std::size_t total_ = 0, peak_ = 0;
  std::uint64_t charged_ = 0, released_ = 0;
};

} // namespace polar::control
