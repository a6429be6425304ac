#include "live_daemon.h"

#include <chrono>
#include <csignal>
#include <thread>
#include <unistd.h>

namespace polar::test {

using namespace std::chrono_literals;

std::string unique_serial(const std::string &prefix, const std::string &tag) {
  return prefix + tag + std::to_string(::getpid() % 100000);
}

std::optional<std::string> word_after(const std::string &text, const std::string &label) {
  const auto at = text.find(label);
  if (at == std::string::npos)
    return std::nullopt;
  const auto begin = at + label.size();
  const auto end = text.find_first_of(", \t\r\n", begin);
  if (end == begin)
    return std::nullopt;
  return text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

std::unique_ptr<ChildProcess> start_fake_camera(const std::string &serial, const std::vector<std::string> &extra,
                                                std::string &error) {
  std::vector<std::string> argv = {binary("tests/polar-fake-camera"), "--serial", serial, "--fps", "10",
                                   "--width", "320", "--height", "256", "--pixel-format", "Mono12p"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  for (int attempt = 0; attempt < 40; ++attempt) {
    auto camera = std::make_unique<ChildProcess>(argv);
    if (camera->wait_for_output("polar-fake-camera: serving", 20s))
      return camera;
    error = camera->output();
    if (camera->stop(SIGKILL, 2s) != 3)
      break; // a real failure, not the port
    std::this_thread::sleep_for(250ms);
  }
  error = "fake camera did not start:\n" + error;
  return nullptr;
}

std::unique_ptr<ChildProcess> start_polard(const std::string &config, DaemonEndpoints &endpoints, std::string &error) {
  auto daemon = std::make_unique<ChildProcess>(std::vector<std::string>{binary("daemon/polard"), "--config", config});
  daemon->wait_for_output("control on", 30s);
  const auto publish = word_after(daemon->output(), "publishing on ");
  const auto control = word_after(daemon->output(), "control on ");
  if (!publish || !control) {
    error = "no endpoints in polard's output:\n" + daemon->output();
    return nullptr;
  }
  endpoints = {*publish, *control, word_after(daemon->output(), "web on ").value_or("")};
  return daemon;
}

} // namespace polar::test
