// polar-fake-camera's GenICam triggers and simulated PTP, driven as polard drives a camera:
// the real binary, opened through Aravis over GigE Vision on loopback
// (tests/fake-camera/trigger_scheduler.h, ptp_clock.h, README.md).
//
// Timing bounds run under ctest -j2 on a loaded 2-core machine: each says what it allows
// for. Only one fake camera can serve 127.0.0.1 at a time, so a camera that finds the port
// taken (exit status 3) is restarted until the other one is gone (as in fake_camera_test.cpp).
#include <arv.h>
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdio>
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

#include "fake_camera_process.h"
#include "tests/fake-camera/frame_index.h"

namespace polar::fake_camera {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using CameraProcess = test::FakeCameraProcess;
using test::fake_camera_binary;
using test::GObjectUnref;
using test::take_error;

std::string unique_serial() {
  static int counter = 0;
  return "TR" + std::to_string(::getpid() % 100000) + "n" + std::to_string(counter++);
}

std::int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct Frame {
  std::uint64_t frame_id = 0;
  std::uint64_t timestamp_ns = 0;        // the camera's (device clock)
  std::uint64_t system_timestamp_ns = 0; // Aravis' host CLOCK_REALTIME at arrival
};

// One camera opened by serial, with one stream (released before its camera process).
class Client {
public:
  ::testing::AssertionResult open(const std::string &serial) {
    const auto deadline = Clock::now() + 10s;
    std::string id;
    while (id.empty() && Clock::now() < deadline) {
      arv_update_device_list();
      for (unsigned i = 0; i < arv_get_n_devices(); ++i)
        if (const char *s = arv_get_device_serial_nbr(i); s && serial == s)
          id = arv_get_device_id(i);
      if (id.empty())
        std::this_thread::sleep_for(100ms);
    }
    if (id.empty())
      return ::testing::AssertionFailure() << "no Aravis device with serial " << serial;
    GError *error = nullptr;
    camera_.reset(arv_camera_new(id.c_str(), &error));
    if (!camera_)
      return ::testing::AssertionFailure() << "arv_camera_new(" << id << "): " << take_error(error);
    return ::testing::AssertionSuccess();
  }
  ~Client() {
    if (stream_)
      arv_camera_stop_acquisition(camera_.get(), nullptr);
    stream_.reset();
    camera_.reset();
  }

  ::testing::AssertionResult check(GError *error, const char *what) {
    if (!error)
      return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << what << ": " << take_error(error);
  }
  ::testing::AssertionResult set_string(const char *feature, const char *value) {
    GError *error = nullptr;
    arv_camera_set_string(camera_.get(), feature, value, &error);
    return check(error, feature);
  }
  ::testing::AssertionResult set_float(const char *feature, double value) {
    GError *error = nullptr;
    arv_camera_set_float(camera_.get(), feature, value, &error);
    return check(error, feature);
  }
  ::testing::AssertionResult set_boolean(const char *feature, bool value) {
    GError *error = nullptr;
    arv_camera_set_boolean(camera_.get(), feature, value, &error);
    return check(error, feature);
  }
  ::testing::AssertionResult execute(const char *feature) {
    GError *error = nullptr;
    arv_camera_execute_command(camera_.get(), feature, &error);
    return check(error, feature);
  }
  ::testing::AssertionResult software_trigger() { // as polard does (Aravis executes TriggerSoftware)
    GError *error = nullptr;
    arv_camera_software_trigger(camera_.get(), &error);
    return check(error, "arv_camera_software_trigger");
  }
  std::string get_string(const char *feature) {
    GError *error = nullptr;
    const char *v = arv_camera_get_string(camera_.get(), feature, &error);
    EXPECT_TRUE(check(error, feature));
    return v ? v : "";
  }
  std::int64_t get_integer(const char *feature) {
    GError *error = nullptr;
    const std::int64_t v = arv_camera_get_integer(camera_.get(), feature, &error);
    EXPECT_TRUE(check(error, feature));
    return v;
  }
  bool get_boolean(const char *feature) {
    GError *error = nullptr;
    const bool v = arv_camera_get_boolean(camera_.get(), feature, &error);
    EXPECT_TRUE(check(error, feature));
    return v;
  }

  ::testing::AssertionResult start_stream() {
    GError *error = nullptr;
    stream_.reset(arv_camera_create_stream(camera_.get(), nullptr, nullptr, &error));
    if (!stream_)
      return check(error, "arv_camera_create_stream");
    g_object_set(stream_.get(), "packet-resend", ARV_GV_STREAM_PACKET_RESEND_NEVER, nullptr);
    const guint payload = arv_camera_get_payload(camera_.get(), &error);
    if (error)
      return check(error, "PayloadSize");
    for (int i = 0; i < 8; ++i)
      arv_stream_push_buffer(stream_.get(), arv_buffer_new(payload, nullptr));
    arv_camera_start_acquisition(camera_.get(), &error);
    return check(error, "AcquisitionStart");
  }
  // The next complete frame, nullopt if none within `timeout`.
  std::optional<Frame> pop(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (auto now = Clock::now(); now < deadline; now = Clock::now()) {
      ArvBuffer *b = arv_stream_timeout_pop_buffer(
          stream_.get(), guint64(std::chrono::duration_cast<std::chrono::microseconds>(deadline - now).count()));
      if (!b)
        return std::nullopt;
      Frame f{arv_buffer_get_frame_id(b), arv_buffer_get_timestamp(b), arv_buffer_get_system_timestamp(b)};
      const bool complete = arv_buffer_get_status(b) == ARV_BUFFER_STATUS_SUCCESS;
      arv_stream_push_buffer(stream_.get(), b);
      if (complete)
        return f;
    }
    return std::nullopt;
  }

private:
  std::unique_ptr<ArvCamera, GObjectUnref> camera_;
  std::unique_ptr<ArvStream, GObjectUnref> stream_;
};

std::uint64_t index_of(const Frame &f) { return first_index_for_frame_id(f.frame_id).value_or(~0ull); }

class FakeCameraTriggerTest : public ::testing::Test {
protected:
  void SetUp() override {
    if (::access(fake_camera_binary().c_str(), X_OK) != 0)
      FAIL() << fake_camera_binary() << " is missing: build the polar-fake-camera target";
  }
  void TearDown() override {
    client_.reset(); // while the camera still answers
    process_.reset();
  }
  // A small window so that frames cost little; the stats line every 0.2 s for the counters.
  void start_camera(std::vector<std::string> extra) {
    const std::string serial = unique_serial();
    std::vector<std::string> args{"--serial", serial,   "--seed",  "3",   "--width", "64",
                                  "--height", "32",     "--stats", "0.2", "--render-threads", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    process_ = std::make_unique<CameraProcess>(args);
    ASSERT_TRUE(process_->start_and_wait_ready()) << "camera did not become ready:\n" << process_->output();
    client_ = std::make_unique<Client>();
    ASSERT_TRUE(client_->open(serial)) << process_->output();
  }
  // Trigger counters as the stats line prints them.
  bool wait_for_triggers(int accepted, int rejected, int overlapped) {
    const std::regex line("triggers " + std::to_string(accepted) + " accepted " + std::to_string(rejected) +
                          " rejected " + std::to_string(overlapped) + " overlapped");
    return process_->wait_for_output(line, 3s); // a few stats intervals, on a loaded machine
  }
  std::unique_ptr<CameraProcess> process_;
  std::unique_ptr<Client> client_;
};

TEST(FakeCameraTriggerOptions, BadValuesAreRefusedNamingTheOption) {
  if (::access(fake_camera_binary().c_str(), X_OK) != 0)
    GTEST_SKIP() << fake_camera_binary() << " is missing";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--trigger-line", "Line4"}, "option --trigger-line: 'Line4' is invalid; accepted: Line0, Line1, Line2, Line3"},
      {{"--ptp-lock-s", "-1"}, "option --ptp-lock-s: '-1' is invalid; accepted: a number in [0, 3600]"},
      {{"--ptp-offset-ns", "2000000000"}, "option --ptp-offset-ns: '2000000000' is invalid"},
      {{"--ptp-jitter-ns", "-5"}, "option --ptp-jitter-ns: '-5' is invalid; accepted: an integer in [0, 100000000]"},
      {{"--ptp-fault-after-s", "x"}, "option --ptp-fault-after-s: 'x' is invalid"},
      {{"--ptp-master", "--ptp-jitter-ns", "10"}, "option --ptp-jitter-ns has no effect with --ptp-master"},
  };
  for (const auto &[args, message] : cases) {
    std::vector<std::string> argv{"--serial", "X"};
    argv.insert(argv.end(), args.begin(), args.end());
    CameraProcess p(argv);
    EXPECT_EQ(p.run_to_exit(), 2) << args.front();
    EXPECT_NE(p.output().find(message), std::string::npos) << p.output();
  }
}

TEST_F(FakeCameraTriggerTest, FreeRunningByDefault) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "20"}));
  EXPECT_EQ(client_->get_string("TriggerMode"), "Off");
  ASSERT_TRUE(client_->start_stream());
  std::vector<std::uint64_t> indices;
  for (int i = 0; i < 4; ++i) {
    const auto f = client_->pop(3s); // 50 ms apart; 3 s for a loaded machine
    ASSERT_TRUE(f) << process_->output();
    indices.push_back(index_of(*f));
  }
  for (std::size_t i = 1; i < indices.size(); ++i)
    EXPECT_EQ(indices[i], indices[i - 1] + 1);
}

TEST_F(FakeCameraTriggerTest, SoftwareTriggersSendOneFrameEachAndNothingElse) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "20"}));
  ASSERT_TRUE(client_->set_string("TriggerMode", "On"));
  ASSERT_TRUE(client_->set_string("TriggerSource", "Software"));
  ASSERT_TRUE(client_->start_stream());
  EXPECT_FALSE(client_->pop(1s)) << "a frame without a trigger";
  std::vector<std::uint64_t> indices;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(client_->software_trigger());
    // 10 ms of exposure, the camera thread's 100 ms idle tick before its first frame, and
    // scheduling on a loaded machine: 3 s.
    const auto f = client_->pop(3s);
    ASSERT_TRUE(f) << "no frame for trigger " << i << "\n" << process_->output();
    indices.push_back(index_of(*f));
  }
  for (std::size_t i = 1; i < indices.size(); ++i)
    EXPECT_EQ(indices[i], indices[i - 1] + 1) << "frame ids are consecutive frame indices";
  EXPECT_FALSE(client_->pop(1s)) << "a frame after the last trigger";
  EXPECT_TRUE(wait_for_triggers(5, 0, 0)) << process_->output();
}

TEST_F(FakeCameraTriggerTest, ATriggerDuringThePreviousFramesExposureIsAnOverlap) {
  ASSERT_NO_FATAL_FAILURE(start_camera({}));
  ASSERT_TRUE(client_->set_string("TriggerMode", "On"));
  ASSERT_TRUE(client_->set_string("TriggerSource", "Software"));
  ASSERT_TRUE(client_->set_float("TriggerDelay", 300000)); // 300 ms: the second command lands inside it
  ASSERT_TRUE(client_->start_stream());
  ASSERT_TRUE(client_->software_trigger());
  // Later than the camera's 0.5 ms register tick (two commands within one tick are one
  // trigger: trigger_scheduler.h), well within the 300 ms even on a loaded machine.
  std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(client_->software_trigger());
  EXPECT_TRUE(client_->pop(3s)) << process_->output();
  EXPECT_FALSE(client_->pop(1s)) << "the overlapping trigger made a frame";
  EXPECT_TRUE(wait_for_triggers(1, 0, 1)) << process_->output();
}

TEST_F(FakeCameraTriggerTest, SoftwareTriggerWhileTheSourceIsALineIsRejected) {
  ASSERT_NO_FATAL_FAILURE(start_camera({}));
  ASSERT_TRUE(client_->set_string("TriggerMode", "On"));
  ASSERT_TRUE(client_->set_string("TriggerSource", "Line0"));
  ASSERT_TRUE(client_->start_stream());
  ASSERT_TRUE(client_->execute("TriggerSoftware"));
  EXPECT_FALSE(client_->pop(1s)) << "a rejected trigger made a frame";
  EXPECT_TRUE(wait_for_triggers(0, 1, 0)) << process_->output();
}

TEST_F(FakeCameraTriggerTest, LineEdgesStartFramesAfterTheDelayStampedAtTheExposureStart) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--trigger-line", "Line1"}));
  ASSERT_TRUE(client_->set_string("TriggerMode", "On"));
  ASSERT_TRUE(client_->set_string("TriggerSource", "Line1"));
  ASSERT_TRUE(client_->set_string("TriggerActivation", "RisingEdge"));
  ASSERT_TRUE(client_->set_float("TriggerDelay", 50000));
  ASSERT_TRUE(client_->set_float("ExposureTime", 100));
  ASSERT_TRUE(client_->start_stream());

  const std::int64_t t0 = realtime_ns();
  process_->signal(SIGUSR1);
  const auto f = client_->pop(3s);
  ASSERT_TRUE(f) << process_->output();
  // The camera stamps the exposure start, its signal handler's CLOCK_REALTIME (without
  // clock options the device clock) + 50 ms: never before t0 + 50 ms; later by the time
  // the kernel takes to run the handler in the camera process, which on a loaded 2-core
  // machine is well under 15 ms.
  const double after_ms = double(std::int64_t(f->timestamp_ns) - t0) / 1e6;
  std::fprintf(stderr, "rising edge: frame stamped %.3f ms after the signal was sent\n", after_ms);
  EXPECT_GE(after_ms, 50.0);
  EXPECT_LE(after_ms, 65.0);
  EXPECT_FALSE(client_->pop(500ms)) << "one edge, one frame";

  process_->signal(SIGUSR2); // a falling edge, while RisingEdge is set
  EXPECT_FALSE(client_->pop(500ms)) << "a falling edge started a frame with RisingEdge";
  EXPECT_TRUE(wait_for_triggers(1, 1, 0)) << process_->output();

  ASSERT_TRUE(client_->set_string("TriggerActivation", "FallingEdge"));
  process_->signal(SIGUSR2);
  const auto g = client_->pop(3s);
  ASSERT_TRUE(g) << "no frame for a falling edge with FallingEdge\n" << process_->output();
  EXPECT_EQ(index_of(*g), index_of(*f) + 1);
  EXPECT_TRUE(wait_for_triggers(2, 1, 0)) << process_->output();
}

TEST_F(FakeCameraTriggerTest, PtpSlaveStampsFramesWithHostTimePlusTheOffset) {
  // A device clock 100 s from its start, far from host time, until PTP locks.
  ASSERT_NO_FATAL_FAILURE(start_camera(
      {"--fps", "20", "--clock-offset-s", "100", "--ptp-lock-s", "1", "--ptp-offset-ns", "3000", "--ptp-jitter-ns",
       "1000"}));
  ASSERT_TRUE(client_->execute("PtpDataSetLatch"));
  EXPECT_EQ(client_->get_string("PtpStatus"), "Disabled");
  EXPECT_EQ(client_->get_string("GevIEEE1588Status"), "Disabled");
  EXPECT_FALSE(client_->get_boolean("PtpEnable"));
  EXPECT_FALSE(client_->get_boolean("GevIEEE1588"));
  ASSERT_TRUE(client_->start_stream());
  const auto before = client_->pop(3s);
  ASSERT_TRUE(before) << process_->output();
  EXPECT_LT(before->timestamp_ns, 1000'000'000'000ull) << "free-running: the device clock near 100 s";

  ASSERT_TRUE(client_->set_boolean("PtpEnable", true));
  EXPECT_TRUE(client_->get_boolean("GevIEEE1588")) << "GevIEEE1588 is PtpEnable's register";
  // Slave 1 s after PtpEnable; 1.5 s leaves 0.5 s for the trigger thread to notice it.
  std::this_thread::sleep_for(1500ms);
  ASSERT_TRUE(client_->execute("PtpDataSetLatch"));
  EXPECT_EQ(client_->get_string("PtpStatus"), "Slave") << process_->output();
  EXPECT_EQ(client_->get_string("GevIEEE1588Status"), "Slave");
  const std::int64_t offset = client_->get_integer("PtpOffsetFromMaster");
  EXPECT_GE(offset, 2000); // 3000 +- 1000 ns
  EXPECT_LE(offset, 4000);

  // Frames stamped before the lock may still be queued: skip to ones sent after it.
  const std::uint64_t locked_ns = std::uint64_t(realtime_ns());
  int checked = 0;
  const auto deadline = Clock::now() + 5s;
  while (checked < 5 && Clock::now() < deadline) {
    const auto f = client_->pop(3s);
    ASSERT_TRUE(f) << process_->output();
    if (f->system_timestamp_ns < locked_ns)
      continue;
    // On host time now: the stamp is the host's clock + 3 us right before the frame is
    // sent, its arrival later by the loopback send and Aravis' receive. 100 ms allows a
    // loaded machine's scheduling; the free-running clock was ~1.7e18 ns away.
    const double lead_ms = (double(f->system_timestamp_ns) - double(f->timestamp_ns)) / 1e6;
    std::fprintf(stderr, "PTP Slave: frame arrived %.3f ms after its stamp\n", lead_ms);
    EXPECT_GE(lead_ms, -1.0) << "a frame stamped after it arrived";
    EXPECT_LE(lead_ms, 100.0);
    ++checked;
  }
  EXPECT_EQ(checked, 5);
  EXPECT_NE(process_->output().find("PTP status Slave at host CLOCK_REALTIME"), std::string::npos)
      << process_->output();
}

TEST_F(FakeCameraTriggerTest, PtpFaultFreeRunsTheClockAgain) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--ptp-lock-s", "0", "--ptp-fault-after-s", "0.5"}));
  ASSERT_TRUE(client_->set_boolean("GevIEEE1588", true));
  EXPECT_TRUE(client_->get_boolean("PtpEnable"));
  // Slave at once, Faulty 0.5 s later; 1.2 s leaves 0.7 s for the trigger thread.
  std::this_thread::sleep_for(1200ms);
  ASSERT_TRUE(client_->execute("PtpDataSetLatch"));
  EXPECT_EQ(client_->get_string("PtpStatus"), "Faulty");
  EXPECT_EQ(client_->get_integer("PtpOffsetFromMaster"), 0);
  EXPECT_TRUE(process_->wait_for_output(std::regex("PTP status Faulty at host CLOCK_REALTIME \\d+ ns; device clock: "
                                                   "\\d+ ns at host CLOCK_REALTIME \\d+ ns, 0.000000 ppm fast"),
                                        2s))
      << process_->output();
  ASSERT_TRUE(client_->set_boolean("PtpEnable", false));
  std::this_thread::sleep_for(100ms); // the trigger thread's tick is 0.5 ms
  ASSERT_TRUE(client_->execute("PtpDataSetLatch"));
  EXPECT_EQ(client_->get_string("PtpStatus"), "Disabled");
}

} // namespace
} // namespace polar::fake_camera
