// camera/device_clock_mapper.h: a simulated camera whose clock runs at a known rate and
// offset, frames whose arrival is late by a minimum latency plus seeded random jitter (and
// now and then a long stall), and the mapping checked against the true host time of each
// frame's device event. Issue 17 asks ≤ 100 µs after 60 s without PTP.
#include "camera/device_clock_mapper.h"

#include <cmath>
#include <cstdint>
#include <gtest/gtest.h>
#include <random>

namespace polar::camera {
namespace {

constexpr std::int64_t kSecond = 1'000'000'000;
constexpr std::int64_t kMinLatency = 400'000; // what no fit can see: it is in every mapped time

// A camera clock: device = offset + (host - start) * (1 + drift), and frames that arrive
// kMinLatency + jitter after their device event.
struct SimulatedCamera {
  double drift_ppm = 50;
  std::uint64_t device_offset = 123'456'789'000;
  std::int64_t start_host = 1'800'000'000 * kSecond; // some CLOCK_REALTIME
  double mean_jitter_ns = 1e6;                        // exponential, like scheduling delays
  double spike_probability = 0.02;                    // a frame delayed by up to 80 ms
  std::mt19937_64 rng{20261218};

  std::uint64_t device_at(std::int64_t host) const {
    return device_offset + std::uint64_t(std::llround(double(host - start_host) * (1 + drift_ppm * 1e-6)));
  }
  std::int64_t arrival_of(std::int64_t host) {
    std::exponential_distribution<double> jitter(1.0 / mean_jitter_ns);
    std::uniform_real_distribution<double> unit(0, 1);
    double late = jitter(rng);
    if (unit(rng) < spike_probability)
      late += 80e6 * unit(rng);
    return host + kMinLatency + std::llround(late);
  }
};

// Feeds `seconds` of frames at `fps` from host time `from`; returns the host time after.
std::int64_t feed(DeviceClockMapper &mapper, SimulatedCamera &camera, std::int64_t from, double seconds, double fps,
                  int *resets = nullptr) {
  const auto step = std::int64_t(double(kSecond) / fps);
  const std::int64_t end = from + std::int64_t(seconds * double(kSecond));
  for (std::int64_t t = from; t < end; t += step)
    if (mapper.observe(camera.device_at(t), camera.arrival_of(t)) && resets)
      ++*resets;
  return end;
}

// The mapping's error at host time `t`, the minimum latency taken out.
double error_ns(const DeviceClockMapper &mapper, const SimulatedCamera &camera, std::int64_t t) {
  auto m = mapper.map(camera.device_at(t));
  EXPECT_TRUE(m.has_value());
  return m ? double(m->host_ns - kMinLatency - t) : 1e18;
}

TEST(DeviceClockMapper, NoMappingBeforeTheWindowSpansTwoSeconds) {
  DeviceClockMapper mapper;
  SimulatedCamera camera;
  const std::int64_t t = feed(mapper, camera, camera.start_host, 1.5, 10);
  EXPECT_FALSE(mapper.map(camera.device_at(t)).has_value());
  feed(mapper, camera, t, 1.0, 10);
  EXPECT_TRUE(mapper.map(camera.device_at(t)).has_value());
}

TEST(DeviceClockMapper, WithinTenMicrosecondsAfterSixtySecondsAtTenFps) {
  DeviceClockMapper mapper;
  SimulatedCamera camera;
  int resets = 0;
  const std::int64_t t = feed(mapper, camera, camera.start_host, 60, 10, &resets);
  EXPECT_EQ(resets, 0);
  EXPECT_LE(std::abs(error_ns(mapper, camera, t)), 10'000);
  EXPECT_LE(std::abs(error_ns(mapper, camera, t - 30 * kSecond)), 10'000);
  auto m = mapper.map(camera.device_at(t));
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->drift_ppm, 50, 0.5);
  EXPECT_LE(m->uncertainty_ns, 20'000);
  EXPECT_EQ(m->pairs, 600u);
}

TEST(DeviceClockMapper, AFastOrSlowClockAndHeavyJitterStayWithinTheIssuesBound) {
  for (double drift : {-200.0, 0.0, 300.0}) {
    DeviceClockMapper mapper;
    SimulatedCamera camera;
    camera.drift_ppm = drift;
    camera.mean_jitter_ns = 5e6; // a loaded host
    camera.spike_probability = 0.1;
    const std::int64_t t = feed(mapper, camera, camera.start_host, 60, 5);
    EXPECT_LE(std::abs(error_ns(mapper, camera, t)), 100'000) << drift << " ppm";
    EXPECT_NEAR(mapper.map(camera.device_at(t))->drift_ppm, drift, 5) << drift << " ppm";
  }
}

// The published uncertainty covers the error: at nearly every frame of the second half
// minute, at each rate and jitter (a frame's error is its mapped time against the truth).
TEST(DeviceClockMapper, TheUncertaintyCoversTheError) {
  for (double jitter : {1e6, 5e6})
    for (double fps : {5.0, 10.0, 24.0}) {
      DeviceClockMapper mapper;
      SimulatedCamera camera;
      camera.mean_jitter_ns = jitter;
      const auto step = std::int64_t(double(kSecond) / fps);
      int frames = 0, covered = 0;
      for (std::int64_t t = camera.start_host; t < camera.start_host + 60 * kSecond; t += step) {
        mapper.observe(camera.device_at(t), camera.arrival_of(t));
        if (t < camera.start_host + 30 * kSecond)
          continue;
        auto m = mapper.map(camera.device_at(t));
        ASSERT_TRUE(m);
        ++frames;
        covered += std::abs(double(m->host_ns - kMinLatency - t)) <= double(m->uncertainty_ns);
      }
      EXPECT_GE(covered, frames * 95 / 100) << jitter << " ns jitter, " << fps << " fps";
    }
}

TEST(DeviceClockMapper, AStallOfTheHostIsNoResetAndLeavesTheLine) {
  DeviceClockMapper mapper;
  SimulatedCamera camera;
  std::int64_t t = feed(mapper, camera, camera.start_host, 20, 10);
  // 3 s in which nothing is delivered, then the 30 frames of it at once.
  const std::int64_t released = t + 3 * kSecond;
  for (int i = 0; i < 30; ++i, t += kSecond / 10)
    EXPECT_FALSE(mapper.observe(camera.device_at(t), released + i * 1000));
  t = feed(mapper, camera, t, 10, 10);
  EXPECT_EQ(mapper.resets(), 0u);
  EXPECT_LE(std::abs(error_ns(mapper, camera, t)), 10'000);
}

TEST(DeviceClockMapper, ACameraRestartStartsTheWindowAgain) {
  DeviceClockMapper mapper;
  SimulatedCamera camera;
  std::int64_t t = feed(mapper, camera, camera.start_host, 30, 10);
  camera.device_offset = 0; // the camera restarted: its clock begins again at 0
  camera.start_host = t;
  int resets = 0;
  t = feed(mapper, camera, t, 1, 10, &resets);
  EXPECT_EQ(resets, 1);
  EXPECT_EQ(mapper.resets(), 1u);
  EXPECT_FALSE(mapper.map(camera.device_at(t)).has_value()) << "a new window, less than 2 s long";
  t = feed(mapper, camera, t, 30, 10, &resets);
  EXPECT_EQ(resets, 1);
  EXPECT_LE(std::abs(error_ns(mapper, camera, t)), 10'000);
}

TEST(DeviceClockMapper, HostClockStepsEitherWayAreResets) {
  for (std::int64_t step : {-2 * kSecond, 2 * kSecond}) {
    DeviceClockMapper mapper;
    SimulatedCamera camera;
    std::int64_t t = feed(mapper, camera, camera.start_host, 20, 10);
    // From now on the host says t + step where it said t: the camera's clock stays.
    camera.start_host += step;
    int resets = 0;
    t = feed(mapper, camera, t + step, 30, 10, &resets);
    EXPECT_EQ(resets, 1) << step;
    EXPECT_LE(std::abs(error_ns(mapper, camera, t)), 10'000) << step;
  }
}

TEST(DeviceClockMapper, TheWindowLetsOldPairsGo) {
  DeviceClockOptions options;
  options.window_ns = 10 * kSecond;
  DeviceClockMapper mapper(options);
  SimulatedCamera camera;
  feed(mapper, camera, camera.start_host, 30, 10);
  EXPECT_LE(mapper.pairs(), 101u);
  EXPECT_GE(mapper.pairs(), 99u);

  DeviceClockOptions few;
  few.max_pairs = 50;
  DeviceClockMapper small(few);
  feed(small, camera, camera.start_host, 30, 10);
  EXPECT_EQ(small.pairs(), 50u);
}

TEST(DeviceClockMapper, TheSameDeviceTimeTwiceIsIgnoredAndBackwardsIsAReset) {
  DeviceClockMapper mapper;
  EXPECT_FALSE(mapper.observe(1000, 5000));
  EXPECT_FALSE(mapper.observe(1000, 5100));
  EXPECT_EQ(mapper.pairs(), 1u);
  EXPECT_TRUE(mapper.observe(999, 5200));
  EXPECT_EQ(mapper.resets(), 1u);
  EXPECT_EQ(mapper.pairs(), 1u);
}

} // namespace
} // namespace polar::camera
