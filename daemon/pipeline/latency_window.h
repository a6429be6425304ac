#pragma once
// Percentiles of the most recent latencies (a fixed ring, so memory is bounded and
// status reflects the last few seconds of frames, not the whole uptime), and, since start,
// a histogram of every latency with fixed bounds (the same for every polard, so that
// Prometheus can aggregate a fleet: /metrics, docs/web.md).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

namespace polar {

// Upper bounds of the histogram's buckets, ms. Never change them: a fleet's histograms
// only add up while every polard uses the same bounds.
inline constexpr std::array<double, 12> kLatencyBucketsMs = {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000};

class LatencyWindow {
public:
  static constexpr std::size_t kCapacity = 256;

  void add(std::uint64_t ns) {
    std::lock_guard lock(mutex_);
    ring_[next_] = ns;
    next_ = (next_ + 1) % kCapacity;
    count_ = std::min(count_ + 1, kCapacity);
    // One bucket per value (the first bound it is within); summary() makes them cumulative.
    for (std::size_t i = 0; i < kLatencyBucketsMs.size(); ++i)
      if (double(ns) <= kLatencyBucketsMs[i] * 1e6) {
        ++buckets_[i];
        break;
      }
    ++total_;
    sum_ns_ += ns;
  }

  struct Summary {
    std::uint64_t p50 = 0, p90 = 0, p99 = 0, max = 0;
    std::size_t samples = 0; // in the recent window
    // Since start: buckets[i] counts the values <= kLatencyBucketsMs[i] (cumulative, as
    // Prometheus counts them); values above the last bound are in `count` only.
    std::array<std::uint64_t, kLatencyBucketsMs.size()> buckets{};
    std::uint64_t count = 0;
    std::uint64_t sum_ns = 0;
  };

  Summary summary() const {
    std::vector<std::uint64_t> v;
    Summary s;
    {
      std::lock_guard lock(mutex_);
      v.assign(ring_.begin(), ring_.begin() + std::ptrdiff_t(count_));
      std::uint64_t below = 0;
      for (std::size_t i = 0; i < buckets_.size(); ++i)
        s.buckets[i] = below += buckets_[i];
      s.count = total_;
      s.sum_ns = sum_ns_;
    }
    s.samples = v.size();
    if (v.empty())
      return s;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) { return v[std::size_t(q * double(v.size() - 1) + 0.5)]; };
    s.p50 = at(0.5);
    s.p90 = at(0.9);
    s.p99 = at(0.99);
    s.max = v.back();
    return s;
  }

private:
  mutable std::mutex mutex_;
  std::array<std::uint64_t, kCapacity> ring_{};
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  std::array<std::uint64_t, kLatencyBucketsMs.size()> buckets_{}; // not cumulative
  std::uint64_t total_ = 0;
  std::uint64_t sum_ns_ = 0;
};

// Events per second over a sliding window of recent event times.
class RateMeter {
public:
  void tick(std::uint64_t now_ns) {
    std::lock_guard lock(mutex_);
    times_[next_] = now_ns;
    next_ = (next_ + 1) % times_.size();
    count_ = std::min(count_ + 1, times_.size());
  }
  // Rate over the events of the last `window_ns` (0 if fewer than two).
  double rate(std::uint64_t now_ns, std::uint64_t window_ns = 3'000'000'000ull) const {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    std::uint64_t oldest = now_ns;
    for (std::size_t i = 0; i < count_; ++i) {
      const std::uint64_t t = times_[(next_ + times_.size() - 1 - i) % times_.size()];
      if (now_ns - t > window_ns)
        break;
      oldest = t;
      ++n;
    }
    if (n < 2)
      return 0.0;
    // n events in the window span (now - oldest]; count intervals from the oldest one.
    const double span = double(now_ns - oldest) / 1e9;
    return span > 0 ? double(n - 1) / span : 0.0;
  }

private:
  mutable std::mutex mutex_;
  std::array<std::uint64_t, 512> times_{};
  std::size_t next_ = 0;
  std::size_t count_ = 0;
};

} // namespace polar
