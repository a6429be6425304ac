// The long soak of issue 22: polard on a fake camera for POLAR_SOAK_SECONDS (skipped when
// unset; the documented run is 1800), with the camera killed (SIGKILL) and restarted every
// 60 s, a status request every 2 s and a snapshot (timeout 15 s) every 15 s, in a private
// network namespace. What must hold: no request that had time left fails (a snapshot waits
// through a reconnect), polard's memory is flat after warm-up, its descriptors and threads
// are flat, and SIGTERM stops it cleanly. Prints one line per minute (RSS, fds, threads of
// polard and its camera worker, requests, failures) for the notes.
//
//   POLAR_SOAK_SECONDS=1800 build/tests/soak_test
//   POLAR_SOAK_DEMOSAIC="method = pfadn\nmodel = /path/to/model.pfadn" (optional [demosaic] lines)
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <dirent.h>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "child_process.h"
#include "live_daemon.h"
#include "polar/v1/control.pb.h"
#include "private_network.h"
#include "process_sockets.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct ProcessFigures {
  double rss_mb = 0.0;
  int fds = 0, threads = 0;
};

int count_entries(const std::string &dir) {
  int n = 0;
  if (DIR *d = ::opendir(dir.c_str())) {
    while (const dirent *e = ::readdir(d))
      n += e->d_name[0] != '.';
    ::closedir(d);
  }
  return n;
}

ProcessFigures figures_of(pid_t pid) {
  ProcessFigures f;
  f.rss_mb = double(test::resident_kib(pid)) / 1024.0;
  f.fds = count_entries("/proc/" + std::to_string(pid) + "/fd");
  f.threads = count_entries("/proc/" + std::to_string(pid) + "/task");
  return f;
}

// One request on a fresh DEALER; the reply or nullopt when none came within `wait`.
std::optional<v1::Reply> ask(zmq::context_t &context, const std::string &endpoint, const v1::Request &request,
                             std::chrono::milliseconds wait) {
  zmq::socket_t dealer(context, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::rcvtimeo, int(wait.count()));
  dealer.connect(endpoint);
  const std::string bytes = request.SerializeAsString();
  std::array<zmq::const_buffer, 2> parts = {zmq::buffer(std::string_view()), zmq::buffer(bytes)};
  std::vector<zmq::message_t> reply;
  v1::Reply r;
  if (!zmq::send_multipart(dealer, parts) || !zmq::recv_multipart(dealer, std::back_inserter(reply)) ||
      reply.size() < 2 || !r.ParseFromArray(reply[1].data(), int(reply[1].size())))
    return std::nullopt;
  return r;
}

// Sends one kind of request every `period` on its own thread and counts the outcomes.
class RequestLoop {
public:
  RequestLoop(zmq::context_t &context, std::string endpoint, std::chrono::milliseconds period,
              std::function<v1::Request()> make, std::chrono::milliseconds wait)
      : context_(context), endpoint_(std::move(endpoint)), period_(period), make_(std::move(make)), wait_(wait),
        thread_([this] { run(); }) {}
  ~RequestLoop() {
    stop_ = true;
    thread_.join();
  }
  int sent() const { return sent_; }
  int failed() const { return failed_; }
  std::vector<std::string> failures() {
    std::lock_guard lock(mutex_);
    return failures_;
  }

private:
  void run() {
    auto next = Clock::now();
    while (!stop_) {
      v1::Request request = make_();
      request.set_request_id(std::uint64_t(++sent_));
      const auto start = Clock::now();
      const auto reply = ask(context_, endpoint_, request, wait_);
      const double took = std::chrono::duration<double>(Clock::now() - start).count();
      if (!reply || reply->has_error()) {
        ++failed_;
        std::lock_guard lock(mutex_);
        failures_.push_back((reply ? v1::ErrorCode_Name(reply->error().code()) + ": " + reply->error().message()
                                   : std::string("no reply")) +
                            " after " + std::to_string(took) + " s");
      }
      next += period_;
      while (!stop_ && Clock::now() < next)
        std::this_thread::sleep_for(20ms);
    }
  }

  zmq::context_t &context_;
  const std::string endpoint_;
  const std::chrono::milliseconds period_;
  const std::function<v1::Request()> make_;
  const std::chrono::milliseconds wait_;
  std::atomic<bool> stop_{false};
  std::atomic<int> sent_{0}, failed_{0};
  std::mutex mutex_;
  std::vector<std::string> failures_;
  std::thread thread_;
};

TEST(SoakTest, CameraRestartsStatusAndSnapshotsForLong) {
  const char *seconds_text = std::getenv("POLAR_SOAK_SECONDS");
  if (!seconds_text)
    GTEST_SKIP() << "the soak runs only when POLAR_SOAK_SECONDS is set (documented run: 1800; docs/security.md)";
  if (auto why = test::enter_private_network())
    GTEST_SKIP() << *why;
  const double seconds = std::atof(seconds_text);
  ASSERT_GE(seconds, 60.0) << "POLAR_SOAK_SECONDS must be at least 60";

  const fs::path dir = fs::temp_directory_path() / ("polar-soak-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string serial = test::unique_serial("PK", "S");
  const std::vector<std::string> camera_options = {"--fps", "10", "--width", "640", "--height", "512"};
  std::string error;
  auto camera = test::start_fake_camera(serial, camera_options, error);
  ASSERT_TRUE(camera) << error;
  const char *demosaic = std::getenv("POLAR_SOAK_DEMOSAIC");
  const fs::path config = dir / (serial + ".conf");
  std::ofstream(config) << "[camera]\nserial = " << serial
                        << "\nlost_after_s = 1\nreconnect_max_backoff_s = 1\n"
                           "[demosaic]\n"
                        << (demosaic ? demosaic : "method = bilinear\nthreads = 2")
                        << "\n[publish]\nendpoint = tcp://127.0.0.1:*\n[control]\nendpoint = tcp://127.0.0.1:*\n";
  test::DaemonEndpoints endpoints;
  auto daemon = test::start_polard(config.string(), endpoints, error);
  ASSERT_TRUE(daemon) << error;

  zmq::context_t context(1);
  RequestLoop status(context, endpoints.control, 2s, [] {
    v1::Request r;
    r.mutable_status();
    return r;
  }, 5s);
  RequestLoop snapshots(context, endpoints.control, 15s, [] {
    v1::Request r;
    r.mutable_snapshot()->set_timeout_ms(15000);
    return r;
  }, 20s);

  struct Minute {
    ProcessFigures polard, worker;
    int workers = 0;
  };
  std::vector<Minute> minutes;
  const auto start = Clock::now();
  auto next_restart = start + 60s, next_sample = start + 60s;
  int restarts = 0;
  std::cout << "minute  polard RSS MB  fds  threads | worker RSS MB  fds  threads | status sent/failed  snapshots "
               "sent/failed  camera restarts\n";
  while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
    std::this_thread::sleep_for(200ms);
    ASSERT_TRUE(daemon->running()) << "polard died:\n" << daemon->output();
    if (Clock::now() >= next_restart) {
      camera->stop(SIGKILL, 5s);
      std::this_thread::sleep_for(1s);
      camera = test::start_fake_camera(serial, camera_options, error);
      ASSERT_TRUE(camera) << error;
      ++restarts;
      next_restart += 60s;
    }
    if (Clock::now() >= next_sample) {
      Minute m;
      m.polard = figures_of(daemon->pid());
      for (pid_t pid : test::process_tree(daemon->pid()))
        if (pid != daemon->pid()) {
          m.worker = figures_of(pid);
          ++m.workers;
        }
      minutes.push_back(m);
      std::cout << std::setw(6) << minutes.size() << std::fixed << std::setprecision(1) << std::setw(15)
                << m.polard.rss_mb << std::setw(5) << m.polard.fds << std::setw(9) << m.polard.threads << " |"
                << std::setw(14) << m.worker.rss_mb << std::setw(5) << m.worker.fds << std::setw(9)
                << m.worker.threads << " |" << std::setw(12) << status.sent() << "/" << status.failed()
                << std::setw(13) << snapshots.sent() << "/" << snapshots.failed() << std::setw(17) << restarts
                << std::endl;
      next_sample += 60s;
    }
  }

  for (const auto &f : status.failures())
    ADD_FAILURE() << "status: " << f;
  for (const auto &f : snapshots.failures())
    ADD_FAILURE() << "snapshot (timeout 15 s): " << f;
  EXPECT_EQ(status.failed(), 0);
  EXPECT_EQ(snapshots.failed(), 0);

  // Flat after a warm-up of three minutes (or the first third of a shorter run).
  const std::size_t warm = std::min<std::size_t>(3, minutes.size() / 3);
  ASSERT_GT(minutes.size(), warm);
  double rss_min = 1e9, rss_max = 0;
  int fds_min = 1 << 30, fds_max = 0, threads_min = 1 << 30, threads_max = 0;
  for (std::size_t i = warm; i < minutes.size(); ++i) {
    const auto &p = minutes[i].polard;
    rss_min = std::min(rss_min, p.rss_mb);
    rss_max = std::max(rss_max, p.rss_mb);
    fds_min = std::min(fds_min, p.fds);
    fds_max = std::max(fds_max, p.fds);
    threads_min = std::min(threads_min, p.threads);
    threads_max = std::max(threads_max, p.threads);
  }
  std::cout << "after warm-up: polard RSS " << rss_min << ".." << rss_max << " MB, fds " << fds_min << ".."
            << fds_max << ", threads " << threads_min << ".." << threads_max << "\n";
  EXPECT_LT(rss_max - rss_min, 20.0) << "polard's memory grows";
  EXPECT_LE(fds_max - fds_min, 2) << "polard's descriptors grow";
  EXPECT_LE(threads_max - threads_min, 2) << "polard's threads grow";

  const auto code = daemon->stop(SIGTERM, 5s);
  ASSERT_TRUE(code.has_value()) << "polard did not stop within 5 s of SIGTERM";
  EXPECT_EQ(*code, 0) << daemon->output();
  fs::remove_all(dir);
}

} // namespace
} // namespace polar
