#include "process_sockets.h"

#include <cstdio>
#include <cstdlib>
#include <dirent.h>
#include <fstream>
#include <map>
#include <sstream>
#include <unistd.h>

namespace polar::test {

namespace {

std::vector<pid_t> all_pids() {
  std::vector<pid_t> pids;
  if (DIR *d = ::opendir("/proc")) {
    while (const dirent *e = ::readdir(d)) {
      char *end = nullptr;
      const long pid = std::strtol(e->d_name, &end, 10);
      if (pid > 0 && end && *end == '\0')
        pids.push_back(pid_t(pid));
    }
    ::closedir(d);
  }
  return pids;
}

pid_t parent_of(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  // "pid (comm) state ppid ...": comm may hold spaces and parentheses, so parse after the last ')'.
  const auto close = text.rfind(')');
  if (close == std::string::npos)
    return 0;
  std::istringstream rest(text.substr(close + 1));
  std::string state;
  pid_t ppid = 0;
  rest >> state >> ppid;
  return ppid;
}

// socket inode -> pid, for the given processes.
std::map<std::uint64_t, pid_t> socket_inodes(const std::vector<pid_t> &pids) {
  std::map<std::uint64_t, pid_t> inodes;
  for (pid_t pid : pids) {
    const std::string dir = "/proc/" + std::to_string(pid) + "/fd";
    DIR *d = ::opendir(dir.c_str());
    if (!d)
      continue;
    while (const dirent *e = ::readdir(d)) {
      char target[128];
      const std::string link = dir + "/" + e->d_name;
      const ssize_t n = ::readlink(link.c_str(), target, sizeof target - 1);
      if (n <= 0)
        continue;
      target[n] = '\0';
      unsigned long long inode = 0;
      if (std::sscanf(target, "socket:[%llu]", &inode) == 1)
        inodes[inode] = pid;
    }
    ::closedir(d);
  }
  return inodes;
}

} // namespace

std::vector<pid_t> process_tree(pid_t root) {
  std::map<pid_t, pid_t> parents;
  for (pid_t pid : all_pids())
    parents[pid] = parent_of(pid);
  std::vector<pid_t> tree;
  for (const auto &[pid, ppid] : parents) {
    for (pid_t p = pid, hops = 0; p > 0 && hops < 64; p = parents.count(p) ? parents[p] : 0, ++hops)
      if (p == root) {
        tree.push_back(pid);
        break;
      }
  }
  return tree;
}

std::vector<UdpSocket> udp_sockets_of_tree(pid_t root) {
  const auto inodes = socket_inodes(process_tree(root));
  std::vector<UdpSocket> sockets;
  std::ifstream udp("/proc/net/udp");
  std::string line;
  std::getline(udp, line); // column titles
  while (std::getline(udp, line)) {
    // "  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  timeout inode"
    unsigned address = 0, port = 0;
    unsigned long long inode = 0;
    if (std::sscanf(line.c_str(), " %*d: %8X:%4X %*8X:%*4X %*2X %*8X:%*8X %*2X:%*8X %*8X %*u %*d %llu", &address,
                    &port, &inode) != 3)
      continue;
    const auto owner = inodes.find(inode);
    if (owner == inodes.end())
      continue;
    // /proc/net/udp prints the address as the raw 32-bit word (network order in memory).
    const std::uint32_t host = ((address & 0xFF) << 24) | ((address & 0xFF00) << 8) | ((address >> 8) & 0xFF00) |
                               (address >> 24);
    sockets.push_back({owner->second, host, std::uint16_t(port), inode});
  }
  return sockets;
}

} // namespace polar::test
