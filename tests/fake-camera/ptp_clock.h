#pragma once
// The fake camera's device clock, with a simulated IEEE 1588 (PTP) port: the clock its
// frames are stamped with, and the PtpStatus / PtpOffsetFromMaster a client latches.
//
// Free-running (PtpEnable false, and before Slave): the --clock-drift-ppm/--clock-offset-s
// clock (without them CLOCK_REALTIME itself), D ppm fast. Enabled: Listening for the first
// half of --ptp-lock-s, Uncalibrated for the second, then Slave, whose clock is host
// CLOCK_REALTIME + --ptp-offset-ns + a uniform jitter of +-(--ptp-jitter-ns) drawn per
// frame (from --seed). --ptp-master: Master as soon as enabled, clock CLOCK_REALTIME.
// --ptp-fault-after-s T: Faulty T s after reaching Slave. Leaving Slave or Master (fault,
// disable) the clock free-runs on from where it was, as a camera's oscillator would, so
// the free-running clock's T0/H0 of describe() only hold until the first PTP lock.
//
// Thread-safe (a mutex): the camera thread stamps frames, the trigger thread latches.
#include <cstdint>
#include <mutex>
#include <optional>
#include <random>
#include <string>

#include "fake_camera_options.h"

namespace polar::fake_camera {

// PtpStatus / GevIEEE1588Status values: the IEEE 1588-2008 portState numbers (8.2.5.3.1).
enum class PtpStatus : std::uint32_t {
  Initializing = 1,
  Faulty = 2,
  Disabled = 3,
  Listening = 4,
  PreMaster = 5,
  Master = 6,
  Passive = 7,
  Uncalibrated = 8,
  Slave = 9,
};
const char *ptp_status_name(PtpStatus s);

std::int64_t host_realtime_ns(); // CLOCK_REALTIME

class PtpClock {
public:
  PtpClock(const FakeCameraOptions &options, std::int64_t start_host_ns);

  // PtpEnable as a client set it, noticed at host time `host_ns`.
  void set_enabled(bool enabled, std::int64_t host_ns);
  // The device clock at host time `host_ns` for a frame: in Slave with a fresh jitter
  // draw (which PtpOffsetFromMaster then reports).
  std::int64_t frame_device_ns(std::int64_t host_ns);
  struct Reading {
    PtpStatus status = PtpStatus::Disabled;
    std::int32_t offset_from_master_ns = 0; // Slave: the last frame's offset; otherwise 0
  };
  Reading read(std::int64_t host_ns);
  // Whether frames keep ArvGvFakeCamera's own timestamp (host time when the frame starts):
  // no clock option and PTP never enabled, the behaviour before PTP existed.
  bool aravis_timestamps() const;
  // "device clock: T0 ns at host CLOCK_REALTIME H0 ns, D ppm fast" (with clock options,
  // else empty), the free-running clock at start.
  std::string describe_free_running() const;
  // "PTP: ..." what PtpEnable does with these options.
  std::string describe_ptp() const;

private:
  void advance(std::int64_t host_ns); // status transitions up to host_ns (never backwards)
  std::int64_t free_running_ns(std::int64_t host_ns) const;
  void free_run_from(std::int64_t host_ns, std::int64_t device_ns);
  std::int64_t draw_offset();

  const FakeCameraOptions options_;
  const bool clock_options_;
  const std::int64_t start_host_ns_;
  mutable std::mutex mutex_;
  std::mt19937_64 random_;
  bool ever_enabled_ = false;
  bool enabled_ = false;
  PtpStatus status_ = PtpStatus::Disabled;
  std::int64_t enabled_host_ns_ = 0;
  std::int64_t slave_host_ns_ = 0;  // when Slave was (or will be) reached
  std::int64_t offset_ns_ = 0;      // Slave: the last drawn offset
  std::int64_t advanced_host_ns_ = 0;
  // The free-running clock: base_device_ns_ at base_host_ns_, drift_ppm fast.
  std::int64_t base_host_ns_ = 0, base_device_ns_ = 0;
  const double drift_ppm_;
};

} // namespace polar::fake_camera
