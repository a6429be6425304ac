// camera/worker_capabilities.h: polard drops CAP_NET_RAW from its effective set, a child it
// execs still has it (root: every capability; under systemd: the ambient set).
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <linux/if_ether.h>

#include "camera/worker_capabilities.h"

namespace polar::camera {
namespace {

// In a forked child (capabilities are per thread; the test process keeps its own).
int in_child(int (*body)()) {
  const pid_t pid = ::fork();
  if (pid == 0)
    ::_exit(body());
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100;
}

bool packet_socket_allowed() {
  const int fd = ::socket(AF_PACKET, SOCK_RAW, 0);
  if (fd >= 0)
    ::close(fd);
  return fd >= 0;
}

TEST(WorkerCapabilities, NetRawLeavesTheEffectiveSetButAnExecdChildHasIt) {
  if (!net_raw_effective())
    GTEST_SKIP() << "this process has no CAP_NET_RAW (run as root or with the capability)";
  ASSERT_TRUE(packet_socket_allowed());
  EXPECT_EQ(in_child([]() -> int {
              bool changed = false;
              if (!drop_effective_net_raw(&changed).ok() || !changed)
                return 1;
              if (net_raw_effective())
                return 2;
              if (packet_socket_allowed())
                return 3; // the point: this process can no longer open a packet socket
              // A dropped capability is dropped once: a second call changes nothing.
              if (!drop_effective_net_raw(&changed).ok() || changed)
                return 4;
              // An exec'd child (here /bin/sh testing nothing but its start) gets it back
              // from the permitted/inheritable/ambient sets (as root: every capability).
              const pid_t pid = ::fork();
              if (pid == 0) {
                // CAP_NET_RAW is bit 13 of CapEff.
                ::execl("/bin/sh", "sh", "-c",
                        "e=$(sed -n 's/^CapEff:[[:space:]]*//p' /proc/self/status); [ $((0x$e & 0x2000)) -ne 0 ]",
                        nullptr);
                ::_exit(127);
              }
              int status = 0;
              ::waitpid(pid, &status, 0);
              return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : 5;
            }),
            0);
  EXPECT_TRUE(net_raw_effective()) << "the test process itself is untouched";
}

} // namespace
} // namespace polar::camera
