#include "child_process.h"

#include <cerrno>
#include <csignal>
#include <fcntl.h>
#include <fstream>
#include <poll.h>
#include <stdexcept>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace polar::test {
namespace {

using Clock = std::chrono::steady_clock;

pid_t spawn(const std::vector<std::string> &argv, int &out_fd) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error("pipe2 failed");
  const pid_t pid = ::fork();
  if (pid < 0)
    throw std::runtime_error("fork failed");
  if (pid == 0) {
    // A test that crashes must not leave a fake camera holding the GigE Vision port.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    std::vector<char *> args;
    for (const auto &a : argv)
      args.push_back(const_cast<char *>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  out_fd = fds[0];
  return pid;
}

int decode_status(int status) {
  if (WIFEXITED(status))
    return WEXITSTATUS(status);
  if (WIFSIGNALED(status))
    return 128 + WTERMSIG(status);
  return -1;
}

} // namespace

ChildProcess::ChildProcess(const std::vector<std::string> &argv) { pid_ = spawn(argv, out_fd_); }

ChildProcess::~ChildProcess() {
  if (running()) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  if (out_fd_ >= 0)
    ::close(out_fd_);
}

bool ChildProcess::running() {
  if (exit_status_)
    return false;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    exit_status_ = decode_status(status);
    return false;
  }
  return r == 0;
}

void ChildProcess::drain(std::chrono::milliseconds timeout) {
  if (out_fd_ < 0)
    return;
  pollfd p{out_fd_, POLLIN, 0};
  if (::poll(&p, 1, int(timeout.count())) <= 0)
    return;
  char buf[4096];
  const ssize_t n = ::read(out_fd_, buf, sizeof buf);
  if (n > 0) {
    output_.append(buf, std::size_t(n));
  } else if (n == 0) {
    ::close(out_fd_);
    out_fd_ = -1;
  }
}

bool ChildProcess::wait_for_output(const std::string &needle, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (output_.find(needle) == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 || (out_fd_ < 0 && !running()))
      return false;
    drain(std::min(left, std::chrono::milliseconds(100)));
  }
  return true;
}

std::optional<int> ChildProcess::stop(int signal, std::chrono::milliseconds timeout) {
  if (running())
    ::kill(pid_, signal);
  const auto deadline = Clock::now() + timeout;
  while (running()) {
    if (Clock::now() > deadline)
      return std::nullopt;
    drain(std::chrono::milliseconds(20));
  }
  // Collect what is left in the pipe (bounded: a grandchild may keep it open).
  while (out_fd_ >= 0 && Clock::now() < deadline + std::chrono::seconds(2))
    drain(std::chrono::milliseconds(100));
  return exit_status_;
}

CommandResult run_command(const std::vector<std::string> &argv, std::chrono::milliseconds timeout) {
  ChildProcess child(argv);
  CommandResult result;
  const auto deadline = Clock::now() + timeout;
  // Keep reading while it runs so the child never blocks on a full pipe.
  while (child.running() && Clock::now() < deadline)
    child.wait_for_output(std::string(1, '\0'), std::chrono::milliseconds(50));
  result.timed_out = child.running();
  result.exit_code = result.timed_out ? -1 : child.stop(SIGKILL, std::chrono::seconds(5)).value_or(-1);
  if (result.timed_out)
    child.stop(SIGKILL, std::chrono::seconds(5));
  result.out = child.output();
  return result;
}

std::string binary(const std::string &relative) { return std::string(POLAR_BINARY_DIR) + "/" + relative; }

long proc_status_number(pid_t pid, const std::string &field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(field, 0) == 0)
      return std::stol(line.substr(field.size()));
  return -1;
}

} // namespace polar::test
