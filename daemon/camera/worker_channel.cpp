#include "camera/worker_channel.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace polar::camera {

void UniqueFd::reset(int fd) {
  if (fd_ >= 0)
    ::close(fd_);
  fd_ = fd;
}

Result<std::pair<UniqueFd, UniqueFd>> make_worker_socketpair() {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, fds) != 0)
    return Status::error(std::string("camera worker: socketpair: ") + std::strerror(errno));
  return std::pair{UniqueFd(fds[0]), UniqueFd(fds[1])};
}

Status send_datagram(int socket, std::string_view bytes, int fd, bool wait) {
  iovec iov{const_cast<char *>(bytes.data()), bytes.size()};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
  if (fd >= 0) {
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    cmsghdr *c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(c), &fd, sizeof fd);
  }
  for (;;) {
    if (::sendmsg(socket, &msg, MSG_NOSIGNAL | (wait ? 0 : MSG_DONTWAIT)) >= 0)
      return Status();
    if (errno != EINTR)
      return Status::error(std::string("camera worker socket: send: ") + std::strerror(errno));
  }
}

ReceiveOutcome receive_datagram(int socket, Datagram &out, std::chrono::milliseconds timeout, std::size_t max_bytes,
                                std::string &why) {
  out.fd.reset();
  pollfd p{socket, POLLIN, 0};
  const int ready = ::poll(&p, 1, int(timeout.count()));
  if (ready == 0 || (ready < 0 && errno == EINTR))
    return ReceiveOutcome::Timeout;
  if (ready < 0) {
    why = std::string("poll: ") + std::strerror(errno);
    return ReceiveOutcome::Closed;
  }
  out.bytes.resize(max_bytes + 1);
  iovec iov{out.bytes.data(), out.bytes.size()};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  alignas(cmsghdr) char control[CMSG_SPACE(4 * sizeof(int))] = {};
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  ssize_t n;
  do
    n = ::recvmsg(socket, &msg, MSG_CMSG_CLOEXEC | MSG_DONTWAIT | MSG_TRUNC);
  while (n < 0 && errno == EINTR);
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
    return ReceiveOutcome::Timeout;
  if (n < 0) {
    why = std::string("recvmsg: ") + std::strerror(errno);
    return ReceiveOutcome::Closed;
  }
  // Take every passed descriptor first, so that none leaks whatever is refused below.
  std::vector<UniqueFd> fds;
  bool other_control = false;
  for (cmsghdr *c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_RIGHTS) {
      const std::size_t count = (c->cmsg_len - CMSG_LEN(0)) / sizeof(int);
      for (std::size_t i = 0; i < count; ++i) {
        int fd;
        std::memcpy(&fd, CMSG_DATA(c) + i * sizeof(int), sizeof fd);
        fds.emplace_back(fd);
      }
    } else {
      other_control = true;
    }
  }
  if (n == 0 && fds.empty())
    return ReceiveOutcome::Closed; // SOCK_SEQPACKET: end of stream (an empty datagram is never sent)
  if (msg.msg_flags & MSG_CTRUNC || other_control || fds.size() > 1) {
    why = "a datagram with more than one descriptor or other control data";
    return ReceiveOutcome::Refused;
  }
  if (std::size_t(n) > max_bytes) {
    why = "a datagram of " + std::to_string(n) + " bytes; at most " + std::to_string(max_bytes);
    return ReceiveOutcome::Refused;
  }
  out.bytes.resize(std::size_t(n));
  if (!fds.empty())
    out.fd = std::move(fds.front());
  return ReceiveOutcome::Message;
}

} // namespace polar::camera
