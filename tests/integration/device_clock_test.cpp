// Issue 17, timestamps without PTP: polar-fake-camera with a device clock of known offset and
// drift (--clock-offset-s, --clock-drift-ppm), polard mapping the frames' device timestamps
// to host time (camera/device_clock_mapper.h; docs/timing.md), each published header's
// device_time checked against the truth the camera printed, and the status' device_clock
// against polarctl status.
#include <chrono>
#include <cmath>
#include <gtest/gtest.h>
#include <regex>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "camera/ptp_settings.h"
#include "child_process.h"
#include "control_request.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "received_frame.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// "device clock: T0 ns at host CLOCK_REALTIME H0 ns, D ppm fast" (fake_camera.h describe_clock).
struct DeviceClockTruth {
  double device_start_ns = 0, host_start_ns = 0, drift_ppm = 0;
  // The host time at which the camera's clock read `device_ns`.
  double host_of(std::uint64_t device_ns) const {
    return host_start_ns + (double(device_ns) - device_start_ns) / (1 + drift_ppm * 1e-6);
  }
};

class DeviceClockTest : public test::LiveDaemonTest {
protected:
  DeviceClockTest() : LiveDaemonTest("polard-clock") {}

  DeviceClockTruth truth() {
    const std::regex line(R"(device clock: (\d+) ns at host CLOCK_REALTIME (\d+) ns, (-?[0-9.]+) ppm fast)");
    std::smatch m;
    const std::string out = camera_->output();
    EXPECT_TRUE(std::regex_search(out, m, line)) << out;
    DeviceClockTruth t;
    if (!m.empty()) {
      t.device_start_ns = std::stod(m[1]);
      t.host_start_ns = std::stod(m[2]);
      t.drift_ppm = std::stod(m[3]);
    }
    return t;
  }


  zmq::context_t context_{1};
};

TEST_F(DeviceClockTest, HeadersCarryTheDeviceTimeAsHostTimeWithinTheBound) {
  const std::string serial = test::unique_serial("PK", "D");
  start_camera(serial, {"--width", "320", "--height", "256", "--fps", "20", "--clock-drift-ppm", "80",
                        "--clock-offset-s", "1000"});
  const DeviceClockTruth clock = truth();
  EXPECT_EQ(clock.drift_ppm, 80);
  EXPECT_EQ(clock.device_start_ns, 1e12);
  test::DaemonEndpoints ep;
  std::string error;
  daemon_ = test::start_polard(write_config(serial, "", "intensity"), ep, error);
  ASSERT_TRUE(daemon_) << error;

  zmq::socket_t sub(context_, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 15000);
  sub.set(zmq::sockopt::subscribe, serial + "/polar");
  sub.connect(ep.publish);

  // 60 s of frames, as the issue's bound is stated: none mapped in the first 2 s of the fit,
  // all after; the error (mapped minus true host time) is the minimum latency plus the
  // fit's error. (The fastest arrivals here vary by ±40 µs from second to second, so a
  // shorter window gets the drift wrong by several ppm: docs/timing.md.)
  struct Sample {
    double error_ns;
    v1::DeviceTime time;
  };
  std::vector<Sample> mapped;
  int unmapped = 0;
  const auto until = Clock::now() + 60s;
  while (Clock::now() < until) {
    auto frame = test::receive_frame(sub);
    ASSERT_TRUE(frame) << daemon_->output();
    const auto &h = frame->header;
    if (!h.has_device_time()) {
      ++unmapped;
      EXPECT_TRUE(mapped.empty()) << "a frame without device_time after the mapping held";
      continue;
    }
    mapped.push_back({double(h.device_time().host_ns()) - clock.host_of(h.timestamp_ns()), h.device_time()});
  }
  ASSERT_GT(mapped.size(), 600u) << unmapped << " frames unmapped";
  EXPECT_GE(unmapped, 20) << "the fit waits for 2 s of frames";
  for (const auto &s : mapped) {
    EXPECT_EQ(s.time.source(), v1::DeviceTime::SOURCE_ARRIVAL_FIT);
    EXPECT_EQ(s.time.resets(), 0u);
  }
  // The last 10 s: the offset is the minimum latency (sending, loopback, the worker process:
  // positive, a few ms at most), constant within the issue's bound of 100 µs.
  double lo = 1e18, hi = -1e18;
  for (std::size_t i = mapped.size() - 200; i < mapped.size(); ++i) {
    lo = std::min(lo, mapped[i].error_ns);
    hi = std::max(hi, mapped[i].error_ns);
  }
  std::cout << "device time as host time, last 10 s: " << lo / 1e3 << " .. " << hi / 1e3
            << " µs after the true host time; drift " << mapped.back().time.drift_ppm() << " ppm (80 set), uncertainty "
            << double(mapped.back().time.uncertainty_ns()) / 1e3 << " µs, " << mapped.back().time.frames()
            << " frames in the fit\n";
  EXPECT_GE(lo, 0) << "mapped before the frame was made";
  EXPECT_LE(hi, 20e6) << "more than 20 ms after it";
  EXPECT_LE(hi - lo, 100e3) << "the mapping moves by more than 100 µs";
  EXPECT_NEAR(mapped.back().time.drift_ppm(), 80, 3);

  // Status: the same mapping, and polarctl says it.
  const auto st = test::ask_status(context_, ep.control);
  ASSERT_TRUE(st.has_device_clock());
  EXPECT_NEAR(st.device_clock().drift_ppm(), 80, 3);
  const auto out = test::run_command({test::binary("client/polarctl"), "status", "--endpoint", ep.control});
  EXPECT_EQ(out.exit_code, 0) << out.out;
  const std::regex clock_line(R"(clock       camera \+(7[7-9]|8[0-3])\.\d\d ppm against the host, mapped within )"
                              R"([0-9.]+ µs \(fit of \d+ frames\), 0 resets)");
  EXPECT_TRUE(std::regex_search(out.out, clock_line)) << out.out;
}

TEST_F(DeviceClockTest, ACameraRestartIsAResetAndTheMappingHoldsAgain) {
  const std::string serial = test::unique_serial("PK", "R");
  const std::vector<std::string> args = {"--width", "320", "--height", "256", "--fps", "20", "--clock-drift-ppm",
                                         "-40", "--clock-offset-s", "500"};
  start_camera(serial, args);
  test::DaemonEndpoints ep;
  std::string error;
  daemon_ = test::start_polard(write_config(serial, "", "intensity"), ep, error);
  ASSERT_TRUE(daemon_) << error;
  auto wait_mapped = [&](std::uint64_t resets) {
    v1::StatusReply st;
    for (auto deadline = Clock::now() + 30s; Clock::now() < deadline; std::this_thread::sleep_for(200ms)) {
      st = test::ask_status(context_, ep.control);
      if (st.has_device_clock() && st.device_clock().resets() == resets)
        break;
    }
    return st;
  };
  auto st = wait_mapped(0);
  ASSERT_TRUE(st.has_device_clock()) << daemon_->output();

  // A new camera process: its clock starts at 500 s again, behind the last frame's.
  camera_.reset();
  start_camera(serial, args);
  st = wait_mapped(1);
  ASSERT_TRUE(st.has_device_clock()) << daemon_->output();
  EXPECT_EQ(st.device_clock().resets(), 1u);
}

// With PTP: polar-fake-camera as a PTP Slave whose clock is host time plus 3 ± 1 µs (the
// offset it reports as PtpOffsetFromMaster); its free-running clock before the lock is 100 s
// off. polard enables PTP, reads the state once a second, and maps Slave timestamps through
// the timescale instead of the arrival fit: within the camera's offset, which is the
// issue's ≤ 10 µs with simulated PTP.
class PtpClockTest : public DeviceClockTest, public ::testing::WithParamInterface<bool> {};

TEST_P(PtpClockTest, ASlaveCamerasTimestampsAreHostTimeWithinItsOffsetFromMaster) {
  const bool tai = GetParam();
  const std::string serial = test::unique_serial("PK", tai ? "A" : "U");
  start_camera(serial, {"--width", "320", "--height", "256", "--fps", "20", "--clock-offset-s", "100", "--ptp-lock-s",
                        "1", "--ptp-offset-ns", "3000", "--ptp-jitter-ns", "1000"});
  test::DaemonEndpoints ep;
  std::string error;
  daemon_ = test::start_polard(
      write_config(serial, "", "intensity", std::string("ptp = on\nptp_timescale = ") + (tai ? "tai" : "utc") + "\n"), ep, error);
  ASSERT_TRUE(daemon_) << error;
  v1::StatusReply st;
  for (auto deadline = Clock::now() + 20s; Clock::now() < deadline; std::this_thread::sleep_for(200ms))
    if ((st = test::ask_status(context_, ep.control)).ptp().in_use())
      break;
  ASSERT_TRUE(st.ptp().in_use()) << st.ptp().DebugString() << daemon_->output();
  EXPECT_TRUE(st.ptp().enabled());
  EXPECT_EQ(st.ptp().status(), "Slave");
  EXPECT_EQ(st.ptp().timescale(), tai ? "tai" : "utc");
  ASSERT_TRUE(st.ptp().has_offset_from_master_ns());
  EXPECT_GE(st.ptp().offset_from_master_ns(), 2000);
  EXPECT_LE(st.ptp().offset_from_master_ns(), 4000);

  zmq::socket_t sub(context_, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 5000);
  sub.set(zmq::sockopt::subscribe, serial + "/polar");
  sub.connect(ep.publish);
  // What polard subtracts from a TAI timestamp: the kernel's TAI-UTC offset, or 37 s.
  const std::int64_t to_realtime = camera::ptp_to_realtime_offset_ns(tai);
  int ptp_frames = 0;
  for (const auto until = Clock::now() + 3s; Clock::now() < until;) {
    auto frame = test::receive_frame(sub);
    ASSERT_TRUE(frame) << daemon_->output();
    const auto &h = frame->header;
    if (!h.has_device_time() || h.device_time().source() != v1::DeviceTime::SOURCE_PTP)
      continue; // a frame of the second before polard read Slave
    ++ptp_frames;
    EXPECT_EQ(std::int64_t(h.device_time().host_ns()), std::int64_t(h.timestamp_ns()) - to_realtime);
    EXPECT_LE(h.device_time().uncertainty_ns(), 10'000u) << "the camera's offset from master";
    EXPECT_EQ(h.device_time().drift_ppm(), 0);
    // The fake camera models a UTC grandmaster: read as TAI, its time is 37 s early.
    const double arrival_after_ms =
        (double(h.host_timestamp_ns()) - double(h.device_time().host_ns()) - double(tai ? to_realtime : 0)) / 1e6;
    EXPECT_GE(arrival_after_ms, -0.01) << "arrived before it was made";
    EXPECT_LE(arrival_after_ms, 100) << "a frame made on the host's time arrives within ms";
  }
  EXPECT_GE(ptp_frames, 20);

  const auto out = test::run_command({test::binary("client/polarctl"), "status", "--endpoint", ep.control});
  EXPECT_EQ(out.exit_code, 0) << out.out;
  const std::regex ptp_line(std::string(R"(ptp         enabled, Slave, offset from master \+[234]\d\d\d ns, timescale )") +
                            (tai ? "tai" : "utc") + ", timestamps used as host time");
  EXPECT_TRUE(std::regex_search(out.out, ptp_line)) << out.out;
  EXPECT_TRUE(std::regex_search(out.out, std::regex(R"(clock       camera on PTP time, mapped within [0-9.]+ µs)")))
      << out.out;
}

INSTANTIATE_TEST_SUITE_P(Timescales, PtpClockTest, ::testing::Values(false, true),
                         [](const auto &info) { return info.param ? "Tai" : "Utc"; });

} // namespace
} // namespace polar
