#include "camera/device_clock_mapper.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace polar::camera {
namespace {

struct Point {
  double x, y;
};

// > 0 when a, b, c turn counter-clockwise.
double cross(const Point &a, const Point &b, const Point &c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

} // namespace

DeviceClockMapper::DeviceClockMapper(DeviceClockOptions options) : options_(options) {}

double DeviceClockMapper::x_of(std::uint64_t device_ns) const {
  return double(std::int64_t(device_ns - pairs_.front().device_ns));
}

double DeviceClockMapper::y_of(const Pair &p) const {
  return double(p.host_ns - pairs_.front().host_ns) - x_of(p.device_ns);
}

std::optional<DeviceClockMapper::Line> DeviceClockMapper::fit(std::size_t first, std::size_t last) const {
  std::vector<Point> hull;
  hull.reserve(last - first);
  double sum_x = 0;
  for (std::size_t i = first; i < last; ++i) {
    const Point p{x_of(pairs_[i].device_ns), y_of(pairs_[i])};
    sum_x += p.x;
    while (hull.size() >= 2 && cross(hull[hull.size() - 2], hull.back(), p) <= 0)
      hull.pop_back();
    hull.push_back(p);
  }
  if (hull.size() < 2)
    return std::nullopt;
  const double mean_x = sum_x / double(last - first);
  std::size_t k = 0;
  while (k + 2 < hull.size() && hull[k + 1].x < mean_x)
    ++k;
  const Point &a = hull[k], &b = hull[k + 1];
  Line line;
  line.slope = (b.y - a.y) / (b.x - a.x);
  line.offset = a.y - line.slope * a.x;
  return line;
}

void DeviceClockMapper::refit() {
  const std::size_t n = pairs_.size();
  line_ = fit(0, n);
  first_half_ = fit(0, n / 2);
  second_half_ = fit(n / 2, n);
}

void DeviceClockMapper::start_again(std::uint64_t device_ns, std::int64_t host_ns) {
  pairs_.clear();
  pairs_.push_back({device_ns, host_ns});
  late_since_.reset();
  ++resets_;
  refit();
}

bool DeviceClockMapper::observe(std::uint64_t device_ns, std::int64_t host_ns) {
  if (pairs_.empty()) {
    pairs_.push_back({device_ns, host_ns});
    refit();
    return false;
  }
  const Pair &back = pairs_.back();
  if (device_ns < back.device_ns) {
    start_again(device_ns, host_ns);
    return true;
  }
  if (device_ns == back.device_ns) // the same device time twice says nothing more
    return false;
  const auto step_ns = double(device_ns - back.device_ns);
  if (auto m = map(device_ns)) {
    const double late_ns = double(host_ns - m->host_ns);
    if (late_ns < -(double(options_.early_tolerance_ns) + options_.max_rate_ppm * 1e-6 * step_ns)) {
      start_again(device_ns, host_ns);
      return true;
    }
    if (late_ns <= double(options_.late_reset_ns))
      late_since_.reset();
    else if (!late_since_)
      late_since_ = device_ns;
    else if (device_ns - *late_since_ >= std::uint64_t(options_.late_for_reset_ns)) {
      start_again(device_ns, host_ns);
      return true;
    }
  } else if (std::abs(double(host_ns - back.host_ns) - step_ns) >
             double(options_.late_reset_ns) + options_.max_rate_ppm * 1e-6 * step_ns) {
    start_again(device_ns, host_ns); // no line yet: device and host time parted by seconds
    return true;
  }
  pairs_.push_back({device_ns, host_ns});
  while (pairs_.size() > options_.max_pairs ||
         (pairs_.size() > 1 && pairs_.back().host_ns - pairs_.front().host_ns > options_.window_ns))
    pairs_.pop_front();
  refit();
  return false;
}

std::optional<ClockMapping> DeviceClockMapper::map(std::uint64_t device_ns) const {
  if (!line_ || pairs_.size() < options_.min_pairs ||
      pairs_.back().device_ns - pairs_.front().device_ns < std::uint64_t(options_.min_span_ns))
    return std::nullopt;
  const double x = x_of(device_ns);
  const double y = line_->at(x);
  ClockMapping m;
  m.host_ns = pairs_.front().host_ns + std::llround(x + y);
  double spread = 0;
  for (const auto &half : {first_half_, second_half_})
    if (half)
      spread = std::max(spread, std::abs(half->at(x) - y));
  // Three times the halves' spread: in simulation (tests/unit/camera/device_clock_mapper_test.cpp)
  // that covers the error at nearly every frame, at 5..24 fps and 1..5 ms of mean jitter.
  m.uncertainty_ns = std::llround(3 * spread);
  m.drift_ppm = (1.0 / (1.0 + line_->slope) - 1.0) * 1e6;
  m.pairs = pairs_.size();
  return m;
}

} // namespace polar::camera
