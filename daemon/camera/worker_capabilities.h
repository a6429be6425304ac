#pragma once
// Process isolation: polard itself never opens the packet socket that CAP_NET_RAW is granted
// for (docs/camera-worker.md), only the camera worker does. This takes CAP_NET_RAW out of the
// calling thread's effective set and keeps it permitted and inheritable (and ambient), so a
// worker started later still gets it at exec. Capabilities are per thread, and threads
// inherit them: call it before polard starts any thread (daemon/main.cpp).
#include "core/status.h"

namespace polar::camera {

// True in `changed` when CAP_NET_RAW was effective and is no longer.
Status drop_effective_net_raw(bool *changed = nullptr);
// Whether CAP_NET_RAW is in the calling thread's effective set.
bool net_raw_effective();

} // namespace polar::camera
