#pragma once
// Real processes for integration tests: run a command to completion with its output
// captured, or keep one running (fake camera, daemon) and kill it whatever happens.
#include <chrono>
#include <optional>
#include <string>
#include <sys/types.h>
#include <vector>

namespace polar::test {

struct CommandResult {
  int exit_code = -1; // -1 if killed by a signal or timed out
  bool timed_out = false;
  std::string out; // stdout and stderr, interleaved
};

// Runs argv[0] with arguments, waits at most `timeout`, captures output.
CommandResult run_command(const std::vector<std::string> &argv,
                          std::chrono::milliseconds timeout = std::chrono::seconds(120));

class ChildProcess {
public:
  // Starts argv; stdout+stderr go to a pipe read by wait_for_output().
  explicit ChildProcess(const std::vector<std::string> &argv);
  ~ChildProcess(); // SIGKILL + reap if still running
  ChildProcess(const ChildProcess &) = delete;
  ChildProcess &operator=(const ChildProcess &) = delete;

  pid_t pid() const { return pid_; }
  bool running();
  // Reads output until `needle` appears (true) or the timeout/exit (false).
  bool wait_for_output(const std::string &needle, std::chrono::milliseconds timeout);
  const std::string &output() const { return output_; }
  // Sends `signal` and waits up to `timeout` for exit; returns the exit code (or
  // 128+signal), nullopt if it did not exit in time.
  std::optional<int> stop(int signal, std::chrono::milliseconds timeout);

private:
  void drain(std::chrono::milliseconds timeout);
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::optional<int> exit_status_;
  std::string output_;
};

// Path of a built binary, e.g. binary("client/polarctl").
std::string binary(const std::string &relative);

// The number after `field` ("VmRSS:", "Threads:") in /proc/PID/status; -1 if unreadable.
long proc_status_number(pid_t pid, const std::string &field);
// A process's resident memory, VmRSS, in KiB; -1 if unreadable.
inline long resident_kib(pid_t pid) { return proc_status_number(pid, "VmRSS:"); }

} // namespace polar::test
