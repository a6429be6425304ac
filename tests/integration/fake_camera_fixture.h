#pragma once
// What the camera integration tests share (camera_supervisor_test.cpp, camera_worker_test.cpp):
// polar-fake-camera processes on loopback (one at a time: GVCP port 3956), the recomputation
// of a received frame from the scene, a log capture, and the gtest fixture.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../fake-camera/capture_settings.h"
#include "../fake-camera/frame_index.h"
#include "camera/aravis_camera.h"
#include "camera/camera_supervisor.h"
#include "child_process.h"
#include "scene/scene.h"

namespace polar::camera {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string fake_camera_path() { return polar::test::binary("tests/polar-fake-camera"); }

std::string unique_serial(const char *tag) {
  static int n = 0;
  return std::string(tag) + std::to_string(::getpid() % 100000) + "-" + std::to_string(++n);
}

// The interface the fake cameras serve on: lo, or POLAR_TEST_FAKE_CAMERA_INTERFACE (an
// IPv4 address of this host) when loopback's GVCP port is taken by something else.
std::string fake_camera_interface() {
  const char *env = std::getenv("POLAR_TEST_FAKE_CAMERA_INTERFACE");
  return env && *env ? env : "lo";
}

// Whether UDP port 3956 (GVCP) is free on the fake camera's address. polar-fake-camera
// announces itself even when another process holds the port (its GVCP requests then go
// to that process), so the test checks first.
bool gvcp_port_free() {
  const std::string iface = fake_camera_interface();
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(3956);
  if (::inet_pton(AF_INET, iface == "lo" ? "127.0.0.1" : iface.c_str(), &a.sin_addr) != 1)
    return true; // an interface name: let the fake camera decide
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  const bool free = fd >= 0 && ::bind(fd, reinterpret_cast<const sockaddr *>(&a), sizeof a) == 0;
  if (fd >= 0)
    ::close(fd);
  return free;
}

// Whether process `pid` holds the GVCP socket on the fake camera's address. When another
// process took the port first, polar-fake-camera still prints its ready line (and our
// requests would reach the other camera), so the test checks the socket's owner.
bool owns_gvcp_port(pid_t pid) {
  const std::string iface = fake_camera_interface();
  in_addr addr{};
  if (::inet_pton(AF_INET, iface == "lo" ? "127.0.0.1" : iface.c_str(), &addr) != 1)
    return true; // an interface name: trust the fake camera
  char local[32];
  std::snprintf(local, sizeof local, "%08X:0F74", addr.s_addr); // /proc/net/udp: host-order hex of the raw u32
  std::FILE *udp = std::fopen("/proc/net/udp", "r");
  if (!udp)
    return true;
  std::vector<std::string> inodes;
  char line[512];
  while (std::fgets(line, sizeof line, udp)) {
    char address[64] = {};
    unsigned long inode = 0;
    if (std::sscanf(line, " %*d: %63s %*s %*s %*s %*s %*s %*s %*s %lu", address, &inode) == 2 &&
        std::string(address) == local)
      inodes.push_back("socket:[" + std::to_string(inode) + "]");
  }
  std::fclose(udp);
  const std::string fd_dir = "/proc/" + std::to_string(pid) + "/fd";
  DIR *d = ::opendir(fd_dir.c_str());
  if (!d)
    return false;
  bool owns = false;
  while (const dirent *e = ::readdir(d)) {
    char target[128] = {};
    const std::string link = fd_dir + "/" + e->d_name;
    const ssize_t n = ::readlink(link.c_str(), target, sizeof target - 1);
    if (n > 0)
      for (const auto &inode : inodes)
        owns |= inode == target;
  }
  ::closedir(d);
  return owns;
}

// One polar-fake-camera process.
class FakeCameraProcess {
public:
  // Starts it and waits for its ready line; retries while another fake camera holds the
  // port. Null (with `why`) when it could not be started within `patience`.
  static std::unique_ptr<FakeCameraProcess> start(const std::string &serial, const std::vector<std::string> &extra,
                                                  std::string &why, std::chrono::seconds patience = 60s) {
    std::vector<std::string> argv = {fake_camera_path(),     "--serial", serial, "--render-threads", "1", "--interface",
                                     fake_camera_interface()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    const auto deadline = Clock::now() + patience;
    for (;;) {
      if (!gvcp_port_free()) {
        if (Clock::now() > deadline) {
          why = "UDP port 3956 on " + fake_camera_interface() + " stayed taken by another process";
          return nullptr;
        }
        std::this_thread::sleep_for(500ms);
        continue;
      }
      auto p = std::make_unique<FakeCameraProcess>();
      p->child_ = std::make_unique<polar::test::ChildProcess>(argv);
      if (p->child_->wait_for_output("polar-fake-camera: serving", 20s)) {
        if (owns_gvcp_port(p->child_->pid()))
          return p;
        why = "another process took UDP port 3956 on " + fake_camera_interface() + " first";
      } else {
        why = p->child_->output();
        if (why.find("could not be bound") == std::string::npos)
          return nullptr;
      }
      if (Clock::now() > deadline)
        return nullptr;
      p.reset();
      std::this_thread::sleep_for(500ms); // another fake camera serves: wait for the port
    }
  }
  ~FakeCameraProcess() = default; // ChildProcess SIGKILLs and reaps
  void kill9() { child_->stop(SIGKILL, 5s); }

private:
  std::unique_ptr<polar::test::ChildProcess> child_;
};

int count_entries(const char *dir) {
  int n = 0;
  if (DIR *d = ::opendir(dir)) {
    while (const dirent *e = ::readdir(d))
      n += e->d_name[0] != '.';
    ::closedir(d);
  }
  return n;
}
int open_fds() { return count_entries("/proc/self/fd"); }
int threads() { return count_entries("/proc/self/task"); }

// Recomputes a received frame from the scene, exactly as the fake camera renders it.
class FrameChecker {
public:
  FrameChecker() {
    auto s = scene::make_scene({.name = "spheres", .seed = 0});
    EXPECT_TRUE(s.ok()) << s.message();
    if (s)
      scene_ = std::move(*s);
  }
  // Empty when the frame is what the camera rendered for its frame id.
  std::string mismatch(const RawFrame &f) {
    const auto index = fake_camera::first_index_for_frame_id(f.frame_id);
    if (!index)
      return "frame id " + std::to_string(f.frame_id) + " is not one the fake camera sends";
    const FrameGeometry &g = f.geometry;
    fake_camera::CaptureSettings s;
    s.region = {g.offset_x, g.offset_y, g.width, g.height, g.reverse_x, g.reverse_y};
    s.pixel_format = *fake_camera::pixel_format_code(g.format->name);
    s.exposure_us = std::uint32_t(std::lround(f.exposure_us));
    s.gain_centi_db = std::uint32_t(std::lround(f.gain_db * 100));
    if (Status st = scene::render_frame(*scene_, *index, s.region, s.exposure(), mosaic_); !st)
      return st.message();
    encode_mosaic(*g.format, mosaic_, bytes_);
    if (bytes_.size() != f.data.size())
      return "size " + std::to_string(f.data.size()) + ", expected " + std::to_string(bytes_.size());
    for (std::size_t i = 0; i < bytes_.size(); ++i)
      if (bytes_[i] != f.data[i])
        return "frame index " + std::to_string(*index) + " differs at byte " + std::to_string(i);
    return {};
  }

private:
  std::unique_ptr<scene::Scene> scene_;
  ImageF mosaic_;
  std::vector<std::uint8_t> bytes_;
};

template <typename Pred> bool wait_until(Pred pred, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!pred()) {
    if (Clock::now() > deadline)
      return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

// Captures the supervisor's log lines (thread-safe).
struct LogCapture {
  std::mutex mutex;
  std::vector<std::string> lines;
  LogFn fn() {
    return [this](LogLevel, const std::string &line) {
      std::lock_guard lock(mutex);
      lines.push_back(line);
      static const auto t0 = Clock::now();
      std::fprintf(stderr, "[camera log %7.3f] %s\n", std::chrono::duration<double>(Clock::now() - t0).count(),
                   line.c_str());
    };
  }
  std::size_t size() {
    std::lock_guard lock(mutex);
    return lines.size();
  }
};

// A fake camera that could not start because the port stayed taken skips the test (the
// environment, not the code); any other failure to start fails it.
#define REQUIRE_CAMERA(camera)                                                                                         \
  do {                                                                                                                 \
    if (!(camera) && !port_taken_.empty())                                                                             \
      GTEST_SKIP() << port_taken_;                                                                                     \
    ASSERT_TRUE(camera);                                                                                               \
  } while (0)

class CameraSupervisorTest : public ::testing::Test {
protected:
  void SetUp() override {
    if (::access(fake_camera_path().c_str(), X_OK) != 0)
      GTEST_SKIP() << fake_camera_path() << " is not built (target polar-fake-camera)";
  }
  // Starts a fake camera or skips the test.
  std::unique_ptr<FakeCameraProcess> start_camera(const std::string &serial, const std::vector<std::string> &extra) {
    std::string why;
    auto p = FakeCameraProcess::start(serial, extra, why);
    if (!p && why.find("port 3956") != std::string::npos)
      port_taken_ = why; // another test or user holds the machine's one fake-camera port
    else if (!p)
      ADD_FAILURE() << "polar-fake-camera did not start: " << why;
    return p;
  }
  std::string port_taken_;
  // Waits for the next frame from the supervisor.
  static bool next(CameraSupervisor &s, RawFrame &f, std::chrono::milliseconds timeout = 10s) {
    return s.next_frame(f, timeout);
  }
  // Reads frames (dropping those of older sessions) until one of `session` arrives.
  static bool next_of_session(CameraSupervisor &s, RawFrame &f, std::uint64_t session,
                              std::chrono::milliseconds timeout = 20s) {
    const auto start = Clock::now();
    while (Clock::now() - start < timeout)
      if (next(s, f, 1s) && f.session == session)
        return true;
    return false;
  }
};

const LogFn kQuiet = [](LogLevel, const std::string &) {};

SupervisorOptions options(LogFn log, int queue_capacity = 4) {
  SupervisorOptions o;
  o.log = std::move(log);
  o.queue_capacity = queue_capacity;
  return o;
}

CameraConfig small_config(const std::string &serial) {
  CameraConfig c;
  c.serial = serial;
  c.width = 320;
  c.height = 240;
  c.pixel_format = "Mono12p";
  c.buffers = 6;
  c.lost_after_s = 1.0;
  c.reconnect_max_backoff_s = 2.0;
  return c;
}

} // namespace
} // namespace polar::camera
