#pragma once
// The gtest fixture of the tests that run polard on a fake camera (live_daemon.h): a
// scratch directory per test, the camera and the daemon as child processes that die with
// the test, and the loopback config those tests run polard on.
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "child_process.h"
#include "live_daemon.h"

namespace polar::test {

class LiveDaemonTest : public ::testing::Test {
protected:
  // `dir_prefix` names this suite's scratch directories: <tmp>/<prefix>-<pid>-<test name>.
  explicit LiveDaemonTest(std::string dir_prefix) : dir_prefix_(std::move(dir_prefix)) {}

  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (dir_prefix_ + "-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    daemon_.reset();
    camera_.reset();
    std::filesystem::remove_all(dir_);
  }

  void start_camera(const std::string &serial, const std::vector<std::string> &extra = {}) {
    std::string error;
    camera_ = start_fake_camera(serial, extra, error);
    ASSERT_TRUE(camera_) << error;
  }

  // Writes dir_/<serial>.conf and returns its path: the fake camera `serial`, loss after
  // 1 s and backoff capped at 1 s (quick reconnects), bilinear on 2 threads, `planes`
  // published, both sockets on tcp://127.0.0.1:*; `extra` is appended, `camera_keys` ("key =
  // value" lines) go into [camera].
  std::string write_config(const std::string &serial, const std::string &extra = "",
                           const std::string &planes = "intensity,aolp,dolp,raw", const std::string &camera_keys = "") {
    const std::filesystem::path path = dir_ / (serial + ".conf");
    std::ofstream(path) << "[camera]\nserial = " << serial
                        << "\nlost_after_s = 1\nreconnect_max_backoff_s = 1\n"
                        << camera_keys
                        << "[demosaic]\nmethod = bilinear\nthreads = 2\n"
                           "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = "
                        << planes << "\n[control]\nendpoint = tcp://127.0.0.1:*\n"
                        << extra;
    return path.string();
  }

  // Starts polard on `config`, which turns [http] on: its endpoints, with `http` read
  // from the start-up line ("web on URL"); a failure is a test failure.
  DaemonEndpoints start_daemon_with_http(const std::string &config) {
    DaemonEndpoints endpoints;
    std::string error;
    daemon_ = start_polard(config, endpoints, error);
    EXPECT_TRUE(daemon_) << error;
    if (daemon_) {
      EXPECT_FALSE(endpoints.http.empty()) << "no 'web on URL' in polard's output:\n" << daemon_->output();
    }
    return endpoints;
  }

  std::filesystem::path dir_;
  std::unique_ptr<ChildProcess> camera_, daemon_;

private:
  std::string dir_prefix_;
};

} // namespace polar::test
