// A reload cannot move a supervisor to another camera (camera/camera_supervisor.h): a config
// naming another serial is logged once, by the supervisor, in either isolation, and the
// supervisor keeps its own. Nothing is started: reconfigure() only hands the config over.
#include <gtest/gtest.h>
#include <mutex>
#include <string>
#include <vector>

#include "camera/camera_supervisor.h"

namespace polar::camera {
namespace {

class SupervisorReload : public ::testing::TestWithParam<Isolation> {
protected:
  std::vector<std::string> errors() {
    std::lock_guard lock(mutex_);
    return errors_;
  }
  SupervisorOptions options() {
    SupervisorOptions o;
    o.isolation = GetParam();
    o.worker_command = {"/bin/false"}; // never started here
    o.log = [this](LogLevel level, const std::string &message) {
      std::lock_guard lock(mutex_);
      if (level == LogLevel::Error)
        errors_.push_back(message);
    };
    return o;
  }

private:
  std::mutex mutex_;
  std::vector<std::string> errors_;
};

TEST_P(SupervisorReload, AnotherSerialIsLoggedOnceAndIgnored) {
  CameraConfig config;
  config.serial = "CAM-A";
  CameraSupervisor supervisor(config, options());
  CameraConfig other = config;
  other.serial = "CAM-B";
  supervisor.reconfigure(other);
  const auto logged = errors();
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_EQ(logged[0], "[camera] serial=CAM-B: a reload cannot change the camera (running for 'CAM-A'); keeping "
                       "'CAM-A' (restart polard for another camera)");
  supervisor.reconfigure(config);
  EXPECT_EQ(errors().size(), 1u) << "the same serial is not an error";
}

INSTANTIATE_TEST_SUITE_P(BothIsolations, SupervisorReload, ::testing::Values(Isolation::Thread, Isolation::Process),
                         [](const auto &info) { return info.param == Isolation::Thread ? "Thread" : "Process"; });

} // namespace
} // namespace polar::camera
