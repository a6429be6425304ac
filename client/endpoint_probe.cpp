#include "endpoint_probe.h"

#include <cerrno>
#include <memory>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace polarctl {
namespace {

struct AddrInfoFree {
  void operator()(addrinfo *a) const { freeaddrinfo(a); }
};

class Fd {
public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0)
      ::close(fd_);
  }
  Fd(const Fd &) = delete;
  Fd &operator=(const Fd &) = delete;
  int get() const { return fd_; }

private:
  int fd_;
};

// One non-blocking connect with a short deadline (loopback answers at once).
Reachability try_connect(const addrinfo &a) {
  Fd fd(::socket(a.ai_family, a.ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a.ai_protocol));
  if (fd.get() < 0)
    return Reachability::Unknown;
  if (::connect(fd.get(), a.ai_addr, a.ai_addrlen) == 0)
    return Reachability::Listening;
  if (errno == ECONNREFUSED)
    return Reachability::Refused;
  if (errno != EINPROGRESS)
    return Reachability::Unknown;
  pollfd p{fd.get(), POLLOUT, 0};
  if (::poll(&p, 1, 1000) != 1)
    return Reachability::Unknown;
  int error = 0;
  socklen_t len = sizeof error;
  if (::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &error, &len) != 0)
    return Reachability::Unknown;
  if (error == 0)
    return Reachability::Listening;
  return error == ECONNREFUSED ? Reachability::Refused : Reachability::Unknown;
}

} // namespace

Reachability probe_endpoint(const std::string &endpoint) {
  constexpr std::string_view scheme = "tcp://";
  if (!endpoint.starts_with(scheme))
    return Reachability::Unknown;
  const std::string rest = endpoint.substr(scheme.size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0)
    return Reachability::Unknown;
  std::string host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo *found = nullptr;
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &found) != 0 || !found)
    return Reachability::Unknown;
  const std::unique_ptr<addrinfo, AddrInfoFree> list(found);
  Reachability result = Reachability::Unknown;
  for (const addrinfo *a = list.get(); a; a = a->ai_next) {
    result = try_connect(*a);
    if (result == Reachability::Listening)
      break;
  }
  return result;
}

std::string no_answer_message(const std::string &endpoint, long timeout_ms) {
  switch (probe_endpoint(endpoint)) {
  case Reachability::Refused:
    return "polard is not running at " + endpoint +
           " (nothing listens there): start it (systemctl start polard@SERIAL) or check the endpoint/serial";
  case Reachability::Listening:
    return "polard at " + endpoint + " did not answer within " + std::to_string(timeout_ms) +
           " ms: it may be busy or stuck (see its log, journalctl -u polard@SERIAL), or use a longer --timeout";
  case Reachability::Unknown: break;
  }
  return "no answer from polard at " + endpoint + " within " + std::to_string(timeout_ms) +
         " ms: is it running (systemctl status polard@SERIAL) and is the endpoint right?";
}

} // namespace polarctl
