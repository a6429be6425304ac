#pragma once
// A camera's clock mapped to host time without PTP (issue 17).
//
// Every frame gives a pair: its device timestamp (the camera's clock: an arbitrary epoch and
// a rate that differs from the host's by tens of ppm) and its host arrival time
// (CLOCK_REALTIME). arrival = host time of the device event + latency, and the latency never
// falls below a minimum (readout, transfer) while scheduling and queueing only ever add to
// it. So the mapping is the line under all pairs of the window that lies closest to them:
// the edge of their lower convex hull at the window's mean device time, which minimises the
// sum of the latencies above the line. A least-squares line would be pulled up by every
// late frame; this one rests on the fastest frames only.
//
// What no fit can see is the minimum latency itself: a mapped time is the host time of the
// device event plus that constant (tens of µs to a few ms on a LAN; PTP removes it).
//
// A reset — the camera restarted or its clock was set (device time went backwards or jumped),
// the host clock was stepped — starts the window again: a pair that arrived earlier than the
// line allows, pairs far later than it for seconds, or device time going backwards.
//
// Pure logic: the caller says what arrived and when; no clock is read here.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

namespace polar::camera {

struct DeviceClockOptions {
  std::int64_t window_ns = 60'000'000'000;  // pairs older than this (host time) are let go
  std::size_t max_pairs = 2048;             // and at most this many, the oldest first
  std::size_t min_pairs = 8;                // no mapping with fewer pairs in the window,
  std::int64_t min_span_ns = 2'000'000'000; // or pairs spanning less device time
  // A pair earlier than the line by more than this (plus max_rate_ppm of the time since the
  // window's last pair) is a reset; so are pairs later than it by more than late_reset_ns
  // for late_for_reset_ns of device time in a row (the host clock stepped forward). A stall
  // of the host's delivery makes a few pairs late by less and less, then they are on time.
  std::int64_t early_tolerance_ns = 20'000'000;
  std::int64_t late_reset_ns = 1'000'000'000;
  std::int64_t late_for_reset_ns = 5'000'000'000;
  double max_rate_ppm = 1000;
};

struct ClockMapping {
  std::int64_t host_ns = 0;        // CLOCK_REALTIME ns of the device time, plus the minimum latency
  std::int64_t uncertainty_ns = 0; // how far the line may be off there: 3x its half-window fits' spread
  double drift_ppm = 0;            // the camera clock's rate against the host's, minus one, in ppm
  std::size_t pairs = 0;           // in the window the line was fitted on
};

class DeviceClockMapper {
public:
  explicit DeviceClockMapper(DeviceClockOptions options = {});

  // A frame's pair. True when it was a reset (the window starts again with this pair).
  bool observe(std::uint64_t device_ns, std::int64_t host_ns);
  // The host time of `device_ns`; nullopt until the window holds min_pairs over min_span_ns.
  std::optional<ClockMapping> map(std::uint64_t device_ns) const;

  std::uint64_t resets() const { return resets_; }
  std::size_t pairs() const { return pairs_.size(); }

private:
  struct Pair {
    std::uint64_t device_ns;
    std::int64_t host_ns;
  };
  // host - front.host = (device - front.device) + offset + slope * (device - front.device),
  // in double ns relative to the window's front pair.
  struct Line {
    double offset = 0, slope = 0;
    double at(double x) const { return offset + slope * x; }
  };
  // The lower hull edge at the mean x of pairs [first, last); nullopt if they span no device time.
  std::optional<Line> fit(std::size_t first, std::size_t last) const;
  void refit();
  void start_again(std::uint64_t device_ns, std::int64_t host_ns);
  double x_of(std::uint64_t device_ns) const;
  double y_of(const Pair &p) const;

  DeviceClockOptions options_;
  std::deque<Pair> pairs_;
  std::optional<Line> line_, first_half_, second_half_; // refit() after every change of pairs_
  std::optional<std::uint64_t> late_since_; // device time of the first of the late pairs in a row
  std::uint64_t resets_ = 0;
};

} // namespace polar::camera
