#pragma once
// Real polard processes, each with its own polar-fake-camera (64x48 Mono8) serving GigE Vision
// on 127.0.0.2, .3 or .4 (one UDP port 3956 each), for the tests of polarctl's triggered
// commands (polarctl_trigger_test.cpp, polarctl_sync_record_test.cpp): the suite enters a
// private network namespace of its own (tests/support/private_network.h) where it may add those
// addresses to lo; skipped where it cannot.
#include <chrono>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "private_network.h"

namespace polar::test {

namespace trigger_cameras {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline CommandResult polarctl(std::vector<std::string> args) {
  args.insert(args.begin(), binary("client/polarctl"));
  return test::run_command(args, 60s);
}

inline std::string joined(const std::vector<std::string> &args) {
  std::string s = "polarctl";
  for (const auto &a : args)
    s += " " + a;
  return s;
}

inline std::string read_text(const fs::path &path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The number after `key": ` at or after `from` in `text` (exact, unlike a JSON double).
inline std::optional<std::uint64_t> json_integer(const std::string &text, const std::string &key, std::size_t from = 0) {
  const std::string needle = "\"" + key + "\": ";
  const auto at = text.find(needle, from);
  if (at == std::string::npos)
    return std::nullopt;
  return std::stoull(text.substr(at + needle.size()));
}

struct Daemon {
  std::string serial, control, publish;
  std::unique_ptr<ChildProcess> camera, polard;
};

class TriggerCamerasTest : public test::LiveDaemonTest {
protected:
  explicit TriggerCamerasTest(const char *name) : LiveDaemonTest(name) {}

  static void SetUpTestSuite() {
    no_network_ = test::enter_private_network();
    if (no_network_)
      return;
    for (const char *address : {"127.0.0.2/8", "127.0.0.3/8", "127.0.0.4/8"}) {
      auto r = test::run_command({"/usr/sbin/ip", "addr", "replace", address, "dev", "lo"}, 10s);
      if (r.exit_code != 0) {
        no_network_ = std::string("cannot add ") + address + " to lo in the private namespace: " + r.out;
        return;
      }
    }
  }

  void SetUp() override {
    if (no_network_)
      GTEST_SKIP() << *no_network_;
    LiveDaemonTest::SetUp();
  }
  void TearDown() override {
    daemons_.clear();
    LiveDaemonTest::TearDown();
  }

  // polar-fake-camera at `address` and its config (trigger = `trigger`); polard is started by
  // start_daemons(), all of them at once. With `ptp`, the camera is a PTP slave as soon as
  // polard enables PTP (its clock is then host time, as a PTP network's would be).
  Daemon &add_camera(const std::string &tag, const std::string &address, const std::string &trigger,
                     bool ptp = false) {
    Daemon &d = daemons_.emplace_back();
    d.serial = test::unique_serial("PT", tag);
    std::string error;
    std::vector<std::string> args = {"--interface", address, "--width", "64", "--height", "48", "--pixel-format",
                                     "Mono8"};
    if (ptp)
      args.insert(args.end(), {"--ptp-lock-s", "0"});
    d.camera = test::start_fake_camera(d.serial, args, error);
    EXPECT_TRUE(d.camera) << error;
    std::ofstream(dir_ / (d.serial + ".conf"))
        << "[camera]\nserial = " << d.serial << "\ntrigger = " << trigger
        << (ptp ? "\nptp = on\nptp_timescale = utc" : "") << "\nlost_after_s = 1\nreconnect_max_backoff_s = 1\n"
           "[demosaic]\nmethod = bilinear\nthreads = 1\n"
           "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = intensity\n"
           "[control]\nendpoint = tcp://127.0.0.1:*\n";
    return d;
  }

  // Starts every camera's polard and waits until each camera streams (polard's status).
  void start_daemons() {
    for (auto &d : daemons_) {
      test::DaemonEndpoints endpoints;
      std::string error;
      d.polard = test::start_polard((dir_ / (d.serial + ".conf")).string(), endpoints, error);
      ASSERT_TRUE(d.polard) << error;
      d.control = endpoints.control;
      d.publish = endpoints.publish;
    }
    // In trigger mode no frame comes to say so in the log: polard's status does.
    for (auto &d : daemons_) {
      const auto deadline = std::chrono::steady_clock::now() + 30s;
      for (;;) {
        auto status = polarctl({"status", "--endpoint", d.control});
        if (status.out.find("state       STREAMING") != std::string::npos)
          break;
        ASSERT_LT(std::chrono::steady_clock::now(), deadline)
            << d.serial << " never streamed:\n" << status.out << "\npolard:\n" << d.polard->output();
        std::this_thread::sleep_for(200ms);
      }
    }
  }

  // `polarctl trigger` until one succeeds (the first trigger after a start may meet a camera
  // that is not streaming yet); the last result.
  CommandResult first_trigger(const Daemon &d) {
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    for (;;) {
      auto r = polarctl({"trigger", "--endpoint", d.control, "--timeout", "3000"});
      if (r.exit_code == 0 || std::chrono::steady_clock::now() > deadline ||
          r.out.find("UNAVAILABLE") == std::string::npos)
        return r;
      std::this_thread::sleep_for(200ms);
    }
  }

  // Three software-triggered cameras on 127.0.0.2-4 (A, B, C), their daemons started, each
  // answering a first trigger; with `ptp`, each daemon also maps its camera's timestamps from
  // PTP (add_camera), so that triggered frames carry device_time from the first.
  void start_three_triggered_cameras(bool ptp = false) {
    add_camera("A", "127.0.0.2", "software", ptp);
    add_camera("B", "127.0.0.3", "software", ptp);
    add_camera("C", "127.0.0.4", "software", ptp);
    ASSERT_FALSE(HasFailure());
    ASSERT_NO_FATAL_FAILURE(start_daemons());
    for (const auto &d : daemons_) {
      if (!ptp)
        break;
      const auto deadline = std::chrono::steady_clock::now() + 20s;
      for (;;) { // polard reads the PTP state once a second
        auto status = polarctl({"status", "--endpoint", d.control});
        if (status.out.find("timestamps used as host time") != std::string::npos)
          break;
        ASSERT_LT(std::chrono::steady_clock::now(), deadline) << d.serial << " never on PTP:\n" << status.out;
        std::this_thread::sleep_for(200ms);
      }
    }
    for (const auto &d : daemons_) {
      auto r = first_trigger(d);
      ASSERT_EQ(r.exit_code, 0) << d.serial << ": " << r.out << "\npolard:\n" << d.polard->output();
    }
  }

  inline static std::optional<std::string> no_network_;
  std::deque<Daemon> daemons_; // add_camera()'s references stay valid
};


} // namespace trigger_cameras

} // namespace polar::test
