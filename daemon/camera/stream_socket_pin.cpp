#include "camera/stream_socket_pin.h"

#include <arpa/inet.h>
#include <cerrno>
#include <cstring>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <vector>

namespace polar::camera {

namespace {

bool is_unconnected_udp_on(int fd, std::uint16_t port) {
  sockaddr_in local{};
  socklen_t len = sizeof local;
  if (::getsockname(fd, reinterpret_cast<sockaddr *>(&local), &len) != 0 || local.sin_family != AF_INET ||
      ntohs(local.sin_port) != port)
    return false;
  int type = 0;
  socklen_t type_len = sizeof type;
  if (::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &type_len) != 0 || type != SOCK_DGRAM)
    return false;
  sockaddr_in peer{};
  len = sizeof peer;
  return ::getpeername(fd, reinterpret_cast<sockaddr *>(&peer), &len) != 0 && errno == ENOTCONN;
}

} // namespace

Status pin_stream_socket(std::uint16_t local_port, const std::string &camera_address, std::uint16_t source_port) {
  in_addr address{};
  if (::inet_pton(AF_INET, camera_address.c_str(), &address) != 1)
    return Status::error("cannot pin the stream socket to camera address '" + camera_address +
                         "': not an IPv4 address");
  if (source_port == 0)
    return Status::error("cannot pin the stream socket: the camera reports stream source port 0");
  std::vector<int> candidates;
  const int max_fd = std::min(::getdtablesize(), 65536);
  for (int fd = 0; fd < max_fd; ++fd)
    if (is_unconnected_udp_on(fd, local_port))
      candidates.push_back(fd);
  if (candidates.size() != 1)
    return Status::error("cannot pin the stream socket: " + std::to_string(candidates.size()) +
                         " unconnected UDP sockets on local port " + std::to_string(local_port) + " (expected 1)");
  sockaddr_in camera{};
  camera.sin_family = AF_INET;
  camera.sin_addr = address;
  camera.sin_port = htons(source_port);
  if (::connect(candidates.front(), reinterpret_cast<const sockaddr *>(&camera), sizeof camera) != 0)
    return Status::error("cannot pin the stream socket on port " + std::to_string(local_port) + " to " +
                         camera_address + ":" + std::to_string(source_port) + ": " + std::strerror(errno));
  return {};
}

} // namespace polar::camera
