#pragma once
// The UDP sockets a process and its descendants hold, read from /proc: where a test
// sends hostile datagrams to reach polard's GigE Vision stream and control sockets
// (Aravis picks their ports; they are not in any output).
#include <cstdint>
#include <string>
#include <sys/types.h>
#include <vector>

namespace polar::test {

struct UdpSocket {
  pid_t pid = 0;
  std::uint32_t address = 0; // IPv4, host byte order (0 = any)
  std::uint16_t port = 0;
  std::uint64_t inode = 0;
};

// Processes whose parent chain reaches `root` (root included).
std::vector<pid_t> process_tree(pid_t root);

// IPv4 UDP sockets (/proc/net/udp of the caller's network namespace) open in `root` or
// any of its descendants.
std::vector<UdpSocket> udp_sockets_of_tree(pid_t root);

} // namespace polar::test
