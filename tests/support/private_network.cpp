#include "private_network.h"

#include <cerrno>
#include <cstring>
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

namespace polar::test {

namespace {

std::optional<std::string> bring_loopback_up() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0)
    return std::string("socket: ") + std::strerror(errno);
  ifreq request{};
  std::strncpy(request.ifr_name, "lo", IFNAMSIZ - 1);
  std::optional<std::string> error;
  if (::ioctl(fd, SIOCGIFFLAGS, &request) != 0)
    error = std::string("SIOCGIFFLAGS lo: ") + std::strerror(errno);
  else {
    request.ifr_flags = short(request.ifr_flags | IFF_UP | IFF_RUNNING);
    if (::ioctl(fd, SIOCSIFFLAGS, &request) != 0)
      error = std::string("SIOCSIFFLAGS lo: ") + std::strerror(errno);
  }
  ::close(fd);
  return error;
}

} // namespace

std::optional<std::string> enter_private_network() {
  static std::optional<std::optional<std::string>> outcome;
  if (outcome)
    return *outcome;
  if (::unshare(CLONE_NEWNET) != 0)
    outcome = std::optional<std::string>(std::string("no private network namespace (unshare(CLONE_NEWNET): ") +
                                         std::strerror(errno) + "; needs root or CAP_SYS_ADMIN)");
  else if (auto error = bring_loopback_up())
    outcome = std::optional<std::string>("private network namespace without loopback: " + *error);
  else
    outcome = std::optional<std::string>();
  return *outcome;
}

} // namespace polar::test
