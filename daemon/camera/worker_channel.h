#pragma once
// The transport between polard and its camera worker: a SOCK_SEQPACKET socketpair (one
// message per datagram, the boundaries kept, the peer's exit seen as end of stream), a
// file descriptor passed with SCM_RIGHTS where a message needs one (the frame ring), and
// an owning fd type. Datagrams over kMaxWorkerMessageBytes are refused when received.
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/status.h"

namespace polar::camera {

// An owned file descriptor, closed when it goes.
class UniqueFd {
public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd &&o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
  UniqueFd &operator=(UniqueFd &&o) noexcept {
    if (this != &o) {
      reset();
      fd_ = std::exchange(o.fd_, -1);
    }
    return *this;
  }
  int get() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }
  int release() { return std::exchange(fd_, -1); }
  void reset(int fd = -1);

private:
  int fd_ = -1;
};

// A connected pair, both ends close-on-exec.
Result<std::pair<UniqueFd, UniqueFd>> make_worker_socketpair();

// Sends one datagram (and `fd` with it when >= 0). With `wait`, blocks while the socket
// buffer is full; without, that is an error (polard never waits on its worker). An error
// when the peer is gone (EPIPE, never SIGPIPE).
Status send_datagram(int socket, std::string_view bytes, int fd = -1, bool wait = true);

struct Datagram {
  std::vector<std::uint8_t> bytes;
  UniqueFd fd; // a passed descriptor, if any (close-on-exec)
};

enum class ReceiveOutcome { Message, Timeout, Closed, Refused };

// Waits up to `timeout` for one datagram. Refused: larger than `max_bytes` (truncated; the
// message names its size) or carrying more than one fd or other control data (all closed).
ReceiveOutcome receive_datagram(int socket, Datagram &out, std::chrono::milliseconds timeout, std::size_t max_bytes,
                                std::string &why);

} // namespace polar::camera
