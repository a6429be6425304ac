#include "camera/worker_capabilities.h"

#include <linux/capability.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace polar::camera {
namespace {

struct Caps {
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[_LINUX_CAPABILITY_U32S_3] = {};
};

constexpr unsigned kWord = CAP_NET_RAW / 32;
constexpr std::uint32_t kBit = 1u << (CAP_NET_RAW % 32);

} // namespace

bool net_raw_effective() {
  Caps c;
  return ::syscall(SYS_capget, &c.header, c.data) == 0 && (c.data[kWord].effective & kBit);
}

Status drop_effective_net_raw(bool *changed) {
  if (changed)
    *changed = false;
  Caps c;
  if (::syscall(SYS_capget, &c.header, c.data) != 0)
    return Status::error(std::string("capget: ") + std::strerror(errno));
  if (!(c.data[kWord].effective & kBit))
    return Status();
  c.data[kWord].effective &= ~kBit; // permitted and inheritable stay: the worker inherits them
  if (::syscall(SYS_capset, &c.header, c.data) != 0)
    return Status::error(std::string("capset (dropping CAP_NET_RAW from the effective set): ") + std::strerror(errno));
  if (changed)
    *changed = true;
  return Status();
}

} // namespace polar::camera
