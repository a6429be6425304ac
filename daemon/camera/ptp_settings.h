#pragma once
// IEEE 1588 (PTP) on a camera (docs/timing.md, "PTP"): [camera] ptp written at open, and the
// camera's PTP state read back. SFNC names first (PtpEnable, PtpStatus, PtpOffsetFromMaster,
// PtpDataSetLatch), then the older GigE Vision ones (GevIEEE1588, GevIEEE1588Status).
#include <cstdint>
#include <optional>
#include <string>

#include "config/daemon_config.h"
#include "core/status.h"

typedef struct _ArvCamera ArvCamera;

namespace polar::camera {

struct PtpReading {
  bool enabled = false;
  std::string status;                          // the PtpStatus entry: "Slave", "Listening", ...
  std::optional<std::int64_t> offset_from_master_ns; // PtpOffsetFromMaster, if the camera has it
  // [camera] ptp_timescale at the read, and what it makes of a timestamp: host = device - this.
  bool tai = true;
  std::int64_t to_realtime_ns = 0;
  bool slave() const { return enabled && status == "Slave"; }
  friend bool operator==(const PtpReading &, const PtpReading &) = default;
};

// ptp = on/off: PtpEnable (or GevIEEE1588); a camera without either is an error for on and
// fine for off. ptp = leave writes nothing.
Status apply_ptp(ArvCamera *camera, const PtpConfig &ptp);

// Latches (PtpDataSetLatch, where the camera has it) and reads the state; nullopt for a
// camera without PtpStatus / GevIEEE1588Status, or when the reads fail. GVCP reads: call it
// where a slow answer does no harm (the supervisor, once a second).
std::optional<PtpReading> read_ptp(ArvCamera *camera);

// What to subtract from a PTP timestamp to get CLOCK_REALTIME: the kernel's TAI-UTC offset
// (adjtimex, set by ptp4l or chrony) for TAI, or 37 s (since 2017) when the kernel has none;
// 0 for UTC.
std::int64_t ptp_to_realtime_offset_ns(bool tai);

} // namespace polar::camera
