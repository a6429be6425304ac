#pragma once
// Pins a GigE Vision stream socket to the camera: the kernel then delivers only datagrams
// from the camera's address and stream source port (GigE Vision 2.0 register SCSP), so a
// packet from any other sender never reaches Aravis' stream parser. Aravis owns the socket
// and offers no such option: we find it among the process's descriptors by its local port
// and connect() it, before acquisition starts. What this cannot stop: a packet forged with
// the camera's own address and port (GigE Vision has no authentication); see
// docs/camera-worker.md.
#include <cstdint>
#include <string>

#include "core/status.h"

namespace polar::camera {

// The GigE Vision bootstrap register holding stream channel 0's source port (SCSP0).
inline constexpr std::uint32_t kStreamChannelSourcePortRegister = 0x0d1c;

// Connects the process's unconnected IPv4 UDP socket bound to `local_port` to
// `camera_address`:`source_port`. Errors name the port and the reason (no such socket,
// more than one, connect failed).
Status pin_stream_socket(std::uint16_t local_port, const std::string &camera_address, std::uint16_t source_port);

} // namespace polar::camera
