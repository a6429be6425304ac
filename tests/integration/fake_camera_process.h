#pragma once
// The polar-fake-camera process as the fake camera's own tests drive it (fake_camera_test.cpp,
// fake_camera_trigger_test.cpp): the real binary with its output in a file, restarted while
// another camera holds the GVCP port, and the GLib helpers their Aravis clients share.
#include <arv.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace polar::fake_camera::test {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

inline constexpr int kExitCannotServe = 3;
inline constexpr char kReady[] = "polar-fake-camera: serving ";

inline std::string fake_camera_binary() { return std::string(POLAR_BINARY_DIR) + "/tests/polar-fake-camera"; }

// The binary with its output in a file (never a pipe nobody drains), killed whatever
// happens; PR_SET_PDEATHSIG also takes it down if this test process dies.
class FakeCameraProcess {
public:
  explicit FakeCameraProcess(std::vector<std::string> args) : args_(std::move(args)) {
    char path[] = "/tmp/polar-fake-camera-test-XXXXXX";
    const int fd = ::mkstemp(path);
    if (fd >= 0)
      ::close(fd);
    log_path_ = path;
  }
  ~FakeCameraProcess() {
    kill_now();
    ::unlink(log_path_.c_str());
  }
  FakeCameraProcess(const FakeCameraProcess &) = delete;
  FakeCameraProcess &operator=(const FakeCameraProcess &) = delete;

  // Starts and waits for the ready line, restarting while another camera holds the port.
  bool start_and_wait_ready(std::chrono::milliseconds timeout = 60s) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      spawn();
      while (Clock::now() < deadline) {
        if (output().find(kReady) != std::string::npos)
          return true;
        if (!running())
          break;
        std::this_thread::sleep_for(20ms);
      }
      if (exit_code_ != kExitCannotServe)
        return false;
      std::this_thread::sleep_for(200ms);
    }
    return false;
  }

  // Runs to completion (for option errors); nullopt on timeout.
  std::optional<int> run_to_exit(std::chrono::milliseconds timeout = 20s) {
    spawn();
    const auto deadline = Clock::now() + timeout;
    while (running()) {
      if (Clock::now() > deadline)
        return std::nullopt;
      std::this_thread::sleep_for(10ms);
    }
    return exit_code_;
  }

  bool running() {
    if (pid_ < 0)
      return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      pid_ = -1;
      return false;
    }
    return r == 0;
  }

  // Sends `signal`; the exit code (128 + signal if killed by it), nullopt if still running
  // after `timeout`.
  std::optional<int> stop(int signal, std::chrono::milliseconds timeout) {
    if (pid_ > 0)
      ::kill(pid_, signal);
    const auto deadline = Clock::now() + timeout;
    while (running()) {
      if (Clock::now() > deadline)
        return std::nullopt;
      std::this_thread::sleep_for(5ms);
    }
    return exit_code_;
  }

  void signal(int s) { ::kill(pid_, s); }

  // Waits until the output matches `pattern` (a stats line, a status line).
  bool wait_for_output(const std::regex &pattern, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!std::regex_search(output(), pattern)) {
      if (Clock::now() > deadline)
        return false;
      std::this_thread::sleep_for(50ms);
    }
    return true;
  }

  std::string output() const {
    std::ifstream in(log_path_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

private:
  void spawn() {
    kill_now();
    exit_code_.reset();
    const int log_fd = ::open(log_path_.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
    const pid_t parent = ::getpid();
    std::vector<std::string> argv{fake_camera_binary()};
    argv.insert(argv.end(), args_.begin(), args_.end());
    std::vector<char *> cargv;
    for (auto &a : argv)
      cargv.push_back(a.data());
    cargv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent)
        ::_exit(126);
      ::dup2(log_fd, STDOUT_FILENO);
      ::dup2(log_fd, STDERR_FILENO);
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
    ::close(log_fd);
  }
  void kill_now() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
    }
  }

  std::vector<std::string> args_;
  std::string log_path_;
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
};

struct GObjectUnref {
  void operator()(gpointer p) const {
    if (p)
      g_object_unref(p);
  }
};

inline std::string take_error(GError *&error) {
  std::string m = error ? error->message : "";
  g_clear_error(&error);
  return m;
}

} // namespace polar::fake_camera::test
