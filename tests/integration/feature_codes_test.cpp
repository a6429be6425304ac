// Issue 22, part 4: the error codes polard sends for feature requests are the documented
// ones (proto/polar/v1/control.proto, proto/README.md): UNAVAILABLE while no camera is open,
// READ_ONLY for a set of DeviceTemperature, which control.proto gives as an example of a get.
// Starts polar-fake-camera: run inside `unshare -n` where another run uses 127.0.0.1:3956.
#include <chrono>
#include <csignal>
#include <gtest/gtest.h>
#include <thread>

#include "child_process.h"
#include "live_daemon.h"
#include "live_daemon_test.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
using test::binary;

class FeatureRequestsOverTheWire : public test::LiveDaemonTest {
protected:
  FeatureRequestsOverTheWire() : LiveDaemonTest("polar-feature-codes") {}
  static test::CommandResult polarctl(std::vector<std::string> args) {
    args.insert(args.begin(), binary("client/polarctl"));
    return test::run_command(args, 60s);
  }
};

TEST_F(FeatureRequestsOverTheWire, DeviceTemperatureIsReadOnlyAndACameraThatIsDownIsUnavailable) {
  const std::string serial = test::unique_serial("FC", "T");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial));
  test::DaemonEndpoints endpoints;
  std::string error;
  daemon_ = test::start_polard(write_config(serial), endpoints, error);
  ASSERT_TRUE(daemon_) << error;
  const std::string control = endpoints.control;

  // Wait for the stream, then read the temperature (the fake camera implements it).
  test::CommandResult got;
  for (int i = 0; i < 100; ++i) {
    got = polarctl({"get", "--endpoint", control, "DeviceTemperature"});
    if (got.exit_code == 0)
      break;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(got.exit_code, 0) << got.out;
  EXPECT_NE(got.out.find("DeviceTemperature = "), std::string::npos) << got.out;
  EXPECT_NE(got.out.find("read-only"), std::string::npos) << got.out;

  auto set = polarctl({"set", "--endpoint", control, "DeviceTemperature", "30"});
  EXPECT_EQ(set.exit_code, 1) << set.out;
  EXPECT_NE(set.out.find("polard refused: READ_ONLY: DeviceTemperature is read-only; writable: ExposureTime"),
            std::string::npos)
      << set.out;

  camera_->stop(SIGKILL, 10s);
  camera_.reset();
  test::CommandResult down;
  for (int i = 0; i < 100; ++i) {
    // (A read the dead camera does not answer before the loss is seen is UNAVAILABLE too.)
    down = polarctl({"get", "--endpoint", control, "ExposureTime"});
    if (down.out.find("not connected") != std::string::npos)
      break;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(down.exit_code, 1) << down.out;
  EXPECT_NE(down.out.find("polard refused: UNAVAILABLE: camera '" + serial + "' is not connected (state "),
            std::string::npos)
      << down.out;
  EXPECT_EQ(down.out.find("BUSY"), std::string::npos) << down.out;
  auto set_down = polarctl({"set", "--endpoint", control, "ExposureTime", "5000"});
  EXPECT_NE(set_down.out.find("polard refused: UNAVAILABLE: "), std::string::npos) << set_down.out;
}

} // namespace
} // namespace polar
