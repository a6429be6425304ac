#include "ptp_clock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace polar::fake_camera {

const char *ptp_status_name(PtpStatus s) {
  switch (s) {
  case PtpStatus::Initializing: return "Initializing";
  case PtpStatus::Faulty: return "Faulty";
  case PtpStatus::Disabled: return "Disabled";
  case PtpStatus::Listening: return "Listening";
  case PtpStatus::PreMaster: return "PreMaster";
  case PtpStatus::Master: return "Master";
  case PtpStatus::Passive: return "Passive";
  case PtpStatus::Uncalibrated: return "Uncalibrated";
  case PtpStatus::Slave: return "Slave";
  }
  return "unknown";
}

std::int64_t host_realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

PtpClock::PtpClock(const FakeCameraOptions &options, std::int64_t start_host_ns)
    : options_(options), clock_options_(options.clock_drift_ppm || options.clock_offset_s),
      start_host_ns_(start_host_ns), random_(options.seed ^ 0x9e3779b97f4a7c15ull),
      drift_ppm_(options.clock_drift_ppm.value_or(0)) {
  // Without clock options the free-running clock is CLOCK_REALTIME itself (offset 0, no drift).
  base_host_ns_ = start_host_ns;
  base_device_ns_ = clock_options_ ? std::llround(options.clock_offset_s.value_or(0) * 1e9) : start_host_ns;
  advanced_host_ns_ = start_host_ns;
}

std::int64_t PtpClock::free_running_ns(std::int64_t host_ns) const {
  const std::int64_t elapsed = host_ns - base_host_ns_;
  return base_device_ns_ + elapsed + std::llround(double(elapsed) * drift_ppm_ * 1e-6);
}

void PtpClock::free_run_from(std::int64_t host_ns, std::int64_t device_ns) {
  base_host_ns_ = host_ns;
  base_device_ns_ = device_ns;
}

std::int64_t PtpClock::draw_offset() {
  if (options_.ptp_jitter_ns == 0)
    return options_.ptp_offset_ns;
  std::uniform_int_distribution<std::int64_t> jitter(-options_.ptp_jitter_ns, options_.ptp_jitter_ns);
  return options_.ptp_offset_ns + jitter(random_);
}

void PtpClock::advance(std::int64_t host_ns) {
  // Frames of a trigger are stamped at their exposure start, before now: the status never
  // goes back in time for them.
  host_ns = std::max(host_ns, advanced_host_ns_);
  advanced_host_ns_ = host_ns;
  if (!enabled_ || options_.ptp_master)
    return;
  if (status_ == PtpStatus::Listening || status_ == PtpStatus::Uncalibrated) {
    if (host_ns >= slave_host_ns_) {
      status_ = PtpStatus::Slave; // the servo steps the clock onto the master's
      offset_ns_ = draw_offset();
    } else if (host_ns >= enabled_host_ns_ + (slave_host_ns_ - enabled_host_ns_) / 2) {
      status_ = PtpStatus::Uncalibrated;
    }
  }
  if (status_ == PtpStatus::Slave && options_.ptp_fault_after_s) {
    const std::int64_t fault_ns = slave_host_ns_ + std::llround(*options_.ptp_fault_after_s * 1e9);
    if (host_ns >= fault_ns) {
      free_run_from(fault_ns, fault_ns + offset_ns_);
      status_ = PtpStatus::Faulty;
    }
  }
}

void PtpClock::set_enabled(bool enabled, std::int64_t host_ns) {
  std::lock_guard lock(mutex_);
  advance(host_ns);
  if (enabled == enabled_)
    return;
  host_ns = advanced_host_ns_;
  if (enabled) {
    ever_enabled_ = true;
    enabled_host_ns_ = host_ns;
    slave_host_ns_ = host_ns + std::llround(options_.ptp_lock_s * 1e9);
    status_ = options_.ptp_master ? PtpStatus::Master : PtpStatus::Listening;
    enabled_ = true;
    advance(host_ns); // --ptp-lock-s 0: Slave at once
    return;
  }
  if (status_ == PtpStatus::Slave)
    free_run_from(host_ns, host_ns + offset_ns_);
  else if (status_ == PtpStatus::Master)
    free_run_from(host_ns, host_ns);
  status_ = PtpStatus::Disabled;
  enabled_ = false;
}

std::int64_t PtpClock::frame_device_ns(std::int64_t host_ns) {
  std::lock_guard lock(mutex_);
  advance(host_ns);
  if (status_ == PtpStatus::Slave) {
    offset_ns_ = draw_offset();
    return host_ns + offset_ns_;
  }
  if (status_ == PtpStatus::Master)
    return host_ns;
  return free_running_ns(host_ns);
}

PtpClock::Reading PtpClock::read(std::int64_t host_ns) {
  std::lock_guard lock(mutex_);
  advance(host_ns);
  // The options bound offset + jitter to +-1.1e9 ns, within the signed 32-bit register.
  return {status_, status_ == PtpStatus::Slave ? std::int32_t(offset_ns_) : 0};
}

bool PtpClock::aravis_timestamps() const {
  std::lock_guard lock(mutex_);
  return !clock_options_ && !ever_enabled_;
}

std::string PtpClock::describe_free_running() const {
  std::lock_guard lock(mutex_);
  char text[160];
  std::snprintf(text, sizeof text, "device clock: %lld ns at host CLOCK_REALTIME %lld ns, %.6f ppm fast",
                static_cast<long long>(base_device_ns_), static_cast<long long>(base_host_ns_), drift_ppm_);
  return text;
}

std::string PtpClock::describe_ptp() const {
  if (options_.ptp_master)
    return "PTP: PtpEnable makes this camera the master (Master, clock CLOCK_REALTIME)";
  char text[200];
  std::snprintf(text, sizeof text,
                "PTP: PtpEnable locks in %g s (Listening, Uncalibrated, Slave); the Slave clock is host "
                "CLOCK_REALTIME %+lld ns +- %lld ns",
                options_.ptp_lock_s, static_cast<long long>(options_.ptp_offset_ns),
                static_cast<long long>(options_.ptp_jitter_ns));
  std::string line = text;
  if (options_.ptp_fault_after_s) {
    std::snprintf(text, sizeof text, "; Faulty %g s after reaching Slave", *options_.ptp_fault_after_s);
    line += text;
  }
  return line;
}

} // namespace polar::fake_camera
