// The camera supervisor in Process isolation (docs/camera-worker.md) against real
// polar-fake-camera processes: Aravis runs in `polard --camera-worker`, frames come over
// shared memory. The crafted GVSP datagram of issue 22 (which makes Aravis 0.8.26 abort)
// kills only the worker; SIGKILL, SIGSTOP (silence) of the worker; features, geometry
// changes and reloads through the worker; every frame bit-exact, sequences never reset,
// no frame id twice. Run it inside `unshare -n` like every fake-camera test.
#include <gtest/gtest.h>

#include "fake_camera_fixture.h"

#include <sys/types.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <set>

namespace polar::camera {
namespace {

std::string polard_path() { return polar::test::binary("daemon/polard"); }

SupervisorOptions worker_options(LogFn log) {
  SupervisorOptions o = options(std::move(log), 8);
  o.isolation = Isolation::Process;
  o.worker_command = {polard_path(), "--camera-worker"};
  o.initial_backoff = std::chrono::milliseconds(250);
  return o;
}

// The UDP ports process `pid` has sockets bound to (its netns' /proc/<pid>/net/udp).
std::vector<int> udp_ports_of(pid_t pid) {
  std::set<std::string> inodes;
  const std::string fd_dir = "/proc/" + std::to_string(pid) + "/fd";
  if (DIR *d = ::opendir(fd_dir.c_str())) {
    while (const dirent *e = ::readdir(d)) {
      char target[128] = {};
      if (::readlink((fd_dir + "/" + e->d_name).c_str(), target, sizeof target - 1) > 0)
        inodes.insert(target);
    }
    ::closedir(d);
  }
  std::vector<int> ports;
  std::FILE *udp = std::fopen(("/proc/" + std::to_string(pid) + "/net/udp").c_str(), "r");
  if (!udp)
    return ports;
  char line[512];
  while (std::fgets(line, sizeof line, udp)) {
    unsigned address = 0, port = 0;
    unsigned long inode = 0;
    if (std::sscanf(line, " %*d: %x:%x %*s %*s %*s %*s %*s %*s %*s %lu", &address, &port, &inode) == 3 &&
        inodes.count("socket:[" + std::to_string(inode) + "]"))
      ports.push_back(int(port));
  }
  std::fclose(udp);
  return ports;
}

// Sends `datagram` to 127.0.0.1:port.
void send_udp(int port, const std::vector<std::uint8_t> &datagram) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(::sendto(fd, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr *>(&a), sizeof a),
            ssize_t(datagram.size()))
      << std::strerror(errno);
  ::close(fd);
}

bool process_exists(pid_t pid) { return ::kill(pid, 0) == 0 || errno != ESRCH; }

// Reads frames; every one must be bit-exact, its sequence above the last, its frame id
// new (the fake camera never repeats one within a test: ids start at 65401 and wrap once
// after 65535 frames).
struct FrameLog {
  FrameChecker checker;
  std::set<std::uint64_t> ids;
  std::uint64_t last_sequence = 0, last_session = 0;
  int frames = 0;

  void check(const RawFrame &f) {
    ++frames;
    EXPECT_EQ(checker.mismatch(f), "") << "frame id " << f.frame_id;
    EXPECT_GT(f.sequence, last_sequence) << "the sequence never goes back or repeats";
    EXPECT_GE(f.session, last_session);
    EXPECT_TRUE(ids.insert(f.frame_id).second) << "frame id " << f.frame_id << " published twice";
    last_sequence = f.sequence;
    last_session = f.session;
  }
  // Reads `n` frames of a session after `session`, within `timeout` of the first.
  ::testing::AssertionResult frames_after(CameraSupervisor &s, std::uint64_t session, int n,
                                          std::chrono::milliseconds timeout, double *first_after_s = nullptr) {
    const auto start = Clock::now();
    RawFrame f;
    int got = 0;
    while (got < n) {
      if (Clock::now() - start > timeout)
        return ::testing::AssertionFailure() << got << " of " << n << " frames after session " << session
                                             << "; state " << camera_state_name(s.state()) << ", last error "
                                             << s.status().last_error;
      if (!s.next_frame(f, 500ms))
        continue;
      check(f);
      if (f.session > session && got++ == 0 && first_after_s)
        *first_after_s = std::chrono::duration<double>(Clock::now() - start).count();
    }
    return ::testing::AssertionSuccess();
  }
};

class CameraWorkerTest : public CameraSupervisorTest {
protected:
  void SetUp() override {
    CameraSupervisorTest::SetUp();
    if (!IsSkipped() && ::access(polard_path().c_str(), X_OK) != 0)
      GTEST_SKIP() << polard_path() << " is not built (target polard)";
  }
};

TEST_F(CameraWorkerTest, StreamsBitExactFramesFromTheWorker) {
  const std::string serial = unique_serial("WS");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  CameraConfig config = small_config(serial);
  config.offset_x = 3;
  config.offset_y = 2;
  config.exposure_us = 5000;
  config.gain_db = 1.5;
  LogCapture log;
  CameraSupervisor supervisor(config, worker_options(log.fn()));
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 15, 20s));
  const pid_t worker = supervisor.worker_pid();
  EXPECT_GT(worker, 0);
  EXPECT_NE(worker, ::getpid());

  const CameraStatus st = supervisor.status();
  EXPECT_EQ(st.state, CameraState::Streaming);
  ASSERT_TRUE(st.info);
  EXPECT_EQ(st.info->serial, serial);
  EXPECT_EQ(st.info->device_id, "Aravis-Fake-" + serial);
  ASSERT_TRUE(st.geometry);
  EXPECT_EQ(st.geometry->offset_x, 3);
  EXPECT_EQ(st.geometry->phase, MosaicPhase::for_region(3, 2, 320, 240));
  EXPECT_GE(st.counters.frames_good, 15u);
  EXPECT_EQ(st.counters.worker_crashes, 0u);
  EXPECT_EQ(st.counters.worker_restarts, 0u);
  EXPECT_EQ(st.counters.frames_rejected, 0u);
  EXPECT_EQ(st.session, 1u);
  ASSERT_TRUE(st.temperature_c);

  supervisor.stop();
  EXPECT_EQ(supervisor.state(), CameraState::Idle);
  EXPECT_FALSE(process_exists(worker)) << "stop() reaps the worker";
}

const std::vector<std::uint8_t> kCraftedDatagram = {0x00, 0x00, 0x00, 0x00, 0x82, 0x00, 0x00, 0x00, 0x00, 0x00,
                                                    0x00, 0x00, 0x00, 0x00, 0x00, 0x05, 0xd5, 0x03, 0x3c, 0x2a};

// Issue 22: one 20-byte extended-ID GVSP datagram made Aravis allocate 57 GB and abort.
// The camera hides its stream source port (SCSP0), so the stream socket cannot be pinned
// to it (stream_socket_pin.h) and the datagram reaches Aravis, in the worker.
TEST_F(CameraWorkerTest, TheCraftedGvspDatagramKillsOnlyTheWorker) {
  const std::string serial = unique_serial("WD");
  auto camera = start_camera(serial, {"--fps", "20", "--no-stream-source-port"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraSupervisor supervisor(small_config(serial), worker_options(log.fn()));
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 5, 20s));
  const pid_t worker = supervisor.worker_pid();
  const std::vector<int> ports = udp_ports_of(worker);
  ASSERT_FALSE(ports.empty()) << "the worker has no UDP socket";

  for (int port : ports)
    send_udp(port, kCraftedDatagram);
  const auto sent = Clock::now();
  ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.worker_crashes >= 1; }, 10s))
      << "the datagram to ports " << ::testing::PrintToString(ports) << " did not end the worker";
  std::printf("worker died %.2f s after the datagram: %s\n",
              std::chrono::duration<double>(Clock::now() - sent).count(), supervisor.status().last_error.c_str());
  EXPECT_FALSE(process_exists(worker));

  double resumed_s = 0;
  ASSERT_TRUE(frames.frames_after(supervisor, frames.last_session, 20, 20s, &resumed_s));
  std::printf("first frame of the new worker %.2f s after the crash was seen\n", resumed_s);
  EXPECT_LT(resumed_s, 8.0);
  const CameraStatus st = supervisor.status();
  EXPECT_EQ(st.counters.worker_crashes, 1u);
  EXPECT_EQ(st.counters.worker_restarts, 1u);
  EXPECT_EQ(st.counters.losses, 1u);
  EXPECT_EQ(st.counters.reconnects, 1u);
  EXPECT_EQ(st.state, CameraState::Streaming);
  EXPECT_NE(st.last_error.find("camera worker (pid " + std::to_string(worker) + ")"), std::string::npos)
      << st.last_error;
  EXPECT_NE(supervisor.worker_pid(), worker);
}

// A camera that reports SCSP0 gets a pinned stream socket: the datagram from another port
// never reaches Aravis, and the worker streams on.
TEST_F(CameraWorkerTest, ThePinnedStreamDropsTheCraftedDatagram) {
  const std::string serial = unique_serial("WP");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraSupervisor supervisor(small_config(serial), worker_options(log.fn()));
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 5, 20s));
  const pid_t worker = supervisor.worker_pid();
  const std::vector<int> ports = udp_ports_of(worker);
  ASSERT_FALSE(ports.empty());
  for (int i = 0; i < 10; ++i)
    for (int port : ports)
      send_udp(port, kCraftedDatagram);
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 20, 20s));
  EXPECT_EQ(supervisor.worker_pid(), worker);
  EXPECT_EQ(supervisor.status().counters.worker_crashes, 0u);
  EXPECT_EQ(supervisor.status().counters.losses, 0u);
}

// A worker dying of a fatal signal (an abort or a fault inside Aravis) first writes CCP = 0
// to the camera from Aravis' own GVCP socket (aravis_camera.h, send_control_release()), so
// the camera lets the next worker take control at once instead of refusing it until its
// heartbeat timeout (3 s). Measured: frames again 1.4-1.7 s after the crash is seen, 2.9-3.2 s
// without the release; the bound leaves room for a loaded machine.
TEST_F(CameraWorkerTest, AWorkerDyingOfAFatalSignalGivesTheCameraBackAtOnce) {
  const std::string serial = unique_serial("WF");
  auto camera = start_camera(serial, {"--fps", "20", "--no-stream-source-port"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraSupervisor supervisor(small_config(serial), worker_options(log.fn()));
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 5, 20s));

  int cycle = 0;
  for (int signal : {SIGABRT, SIGSEGV}) {
    ++cycle;
    const pid_t worker = supervisor.worker_pid();
    ASSERT_GT(worker, 0);
    ASSERT_EQ(::kill(worker, signal), 0);
    ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.worker_crashes == std::uint64_t(cycle); }, 10s));
    EXPECT_NE(supervisor.status().last_error.find("signal " + std::to_string(signal)), std::string::npos)
        << "the worker dies of the signal itself: " << supervisor.status().last_error;
    double resumed_s = 0;
    ASSERT_TRUE(frames.frames_after(supervisor, frames.last_session, 10, 20s, &resumed_s)) << "signal " << signal;
    std::printf("signal %d: frames again %.2f s after the crash was seen\n", signal, resumed_s);
    EXPECT_LT(resumed_s, 2.4) << "the new worker waited for the camera to drop the dead one's control channel";
  }
  EXPECT_EQ(supervisor.status().counters.worker_restarts, 2u);
}

TEST_F(CameraWorkerTest, AKilledWorkerIsRestartedAndCountedAndItsRequestsAnswered) {
  const std::string serial = unique_serial("WK");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraSupervisor supervisor(small_config(serial), worker_options(log.fn()));
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 5, 20s));

  constexpr int kCycles = 2;
  int fds_after_first = -1, threads_after_first = -1;
  for (int cycle = 1; cycle <= kCycles; ++cycle) {
    const pid_t worker = supervisor.worker_pid();
    ASSERT_GT(worker, 0);
    // A request the worker holds when it dies is answered Unavailable, not forgotten.
    ASSERT_EQ(::kill(worker, SIGSTOP), 0);
    std::promise<FeatureResult<FeatureValue>> answer;
    supervisor.set_feature("ExposureTime", FeatureValue(6000.0),
                           [&](FeatureResult<FeatureValue> r) { answer.set_value(std::move(r)); });
    ASSERT_EQ(::kill(worker, SIGKILL), 0);
    auto future = answer.get_future();
    ASSERT_EQ(future.wait_for(10s), std::future_status::ready);
    const FeatureResult<FeatureValue> r = future.get();
    ASSERT_TRUE(is_error(r));
    EXPECT_EQ(error_of(r).code, FeatureErrorCode::Unavailable) << error_of(r).message;
    EXPECT_NE(error_of(r).message.find("signal 9"), std::string::npos) << error_of(r).message;

    ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.worker_crashes == std::uint64_t(cycle); }, 10s));
    double resumed_s = 0;
    ASSERT_TRUE(frames.frames_after(supervisor, frames.last_session, 10, 20s, &resumed_s)) << "cycle " << cycle;
    std::printf("cycle %d: frames again %.2f s after the kill was seen\n", cycle, resumed_s);
    EXPECT_LT(resumed_s, 8.0);
    if (cycle == 1) {
      fds_after_first = open_fds();
      threads_after_first = threads();
    }
  }
  EXPECT_EQ(open_fds(), fds_after_first) << "file descriptors leak across worker restarts";
  EXPECT_EQ(threads(), threads_after_first) << "threads leak across worker restarts";
  const CameraStatus st = supervisor.status();
  EXPECT_EQ(st.counters.worker_crashes, std::uint64_t(kCycles));
  EXPECT_EQ(st.counters.worker_restarts, std::uint64_t(kCycles));
  EXPECT_EQ(st.counters.losses, std::uint64_t(kCycles));
  EXPECT_EQ(st.counters.reconnects, std::uint64_t(kCycles));
  EXPECT_EQ(st.counters.frames_rejected, 0u);
  EXPECT_EQ(st.session, std::uint64_t(kCycles + 1)) << "sessions keep counting across workers";
  EXPECT_GE(st.counters.frames_good, std::uint64_t(frames.frames));
}

TEST_F(CameraWorkerTest, ASilentWorkerIsKilledAndReplaced) {
  const std::string serial = unique_serial("WQ");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  SupervisorOptions o = worker_options(log.fn());
  o.worker_silence_limit = 1500ms;
  CameraSupervisor supervisor(small_config(serial), o);
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 5, 20s));
  const pid_t worker = supervisor.worker_pid();
  ASSERT_EQ(::kill(worker, SIGSTOP), 0);
  ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.worker_crashes == 1; }, 10s));
  EXPECT_NE(supervisor.status().last_error.find("sent nothing for"), std::string::npos)
      << supervisor.status().last_error;
  EXPECT_FALSE(process_exists(worker));
  ASSERT_TRUE(frames.frames_after(supervisor, frames.last_session, 5, 20s));
}

TEST_F(CameraWorkerTest, FeaturesGeometryAndReloadsGoThroughTheWorker) {
  const std::string serial = unique_serial("WF");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraConfig config = small_config(serial);
  CameraSupervisor supervisor(config, worker_options(log.fn()));
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 3, 20s));

  auto v = supervisor.set_feature("ExposureTime", FeatureValue(8000.0), 10s);
  ASSERT_FALSE(is_error(v)) << error_of(v).message;
  EXPECT_DOUBLE_EQ(std::get<double>(value_of(v)), 8000.0);
  v = supervisor.get_feature("ExposureTime", 10s);
  ASSERT_FALSE(is_error(v)) << error_of(v).message;
  EXPECT_DOUBLE_EQ(std::get<double>(value_of(v)), 8000.0);
  RawFrame f;
  // Frames already exposed when the value changed may carry the new value (the loop stamps
  // the setting in force, in both isolations), so their pixels are checked only after the
  // geometry change below, which restarts the stream.
  ASSERT_TRUE(wait_until([&] { return supervisor.next_frame(f, 1s) && f.exposure_us == 8000.0; }, 10s));

  // Refusals come back with their codes.
  v = supervisor.set_feature("ExposureTime", FeatureValue(5e6), 10s);
  ASSERT_TRUE(is_error(v));
  EXPECT_EQ(error_of(v).code, FeatureErrorCode::InvalidValue);
  EXPECT_NE(error_of(v).message.find("20..1000000"), std::string::npos) << error_of(v).message;
  v = supervisor.get_feature("NoSuchFeature", 10s);
  ASSERT_TRUE(is_error(v));
  EXPECT_EQ(error_of(v).code, FeatureErrorCode::UnknownFeature);
  v = supervisor.set_feature("DeviceTemperature", FeatureValue(20.0), 10s);
  ASSERT_TRUE(is_error(v));
  EXPECT_EQ(error_of(v).code, FeatureErrorCode::ReadOnly);
  v = supervisor.get_feature("DeviceTemperature", 10s);
  ASSERT_FALSE(is_error(v)) << error_of(v).message;

  std::promise<FeatureResult<NamedFeatureValues>> got;
  supervisor.get_features({"Width", "Gain"}, [&](FeatureResult<NamedFeatureValues> r) { got.set_value(std::move(r)); });
  auto future = got.get_future();
  ASSERT_EQ(future.wait_for(10s), std::future_status::ready);
  const FeatureResult<NamedFeatureValues> both = future.get();
  ASSERT_FALSE(is_error(both)) << error_of(both).message;
  ASSERT_EQ(value_of(both).size(), 2u);
  EXPECT_EQ(std::get<std::int64_t>(value_of(both)[0].second), 320);

  // A geometry feature: the stream restarts with the new window.
  v = supervisor.set_feature("Width", FeatureValue(std::int64_t(256)), 10s);
  ASSERT_FALSE(is_error(v)) << error_of(v).message;
  ASSERT_TRUE(wait_until([&] { return supervisor.next_frame(f, 1s) && f.geometry.width == 256; }, 10s));
  frames.check(f);
  EXPECT_DOUBLE_EQ(f.exposure_us, 8000.0);
  EXPECT_EQ(f.data.size(), image_bytes(*f.geometry.format, 256, 240));

  // A reload reopens the camera with the new config.
  config.height = 200;
  config.width = 320;
  supervisor.reconfigure(config);
  ASSERT_TRUE(wait_until([&] { return supervisor.next_frame(f, 1s) && f.geometry.height == 200; }, 20s));
  frames.check(f);
  EXPECT_EQ(f.geometry.width, 320);
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 5, 10s));
  EXPECT_EQ(supervisor.status().counters.worker_crashes, 0u);
}

// The camera going away is the worker's business (its own reconnect loop), not a crash.
TEST_F(CameraWorkerTest, TheWorkerReconnectsToARestartedCamera) {
  const std::string serial = unique_serial("WC");
  const std::vector<std::string> args = {"--fps", "20"};
  auto camera = start_camera(serial, args);
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraConfig config = small_config(serial);
  config.reconnect_max_backoff_s = 1.0;
  CameraSupervisor supervisor(config, worker_options(log.fn()));
  supervisor.start();
  FrameLog frames;
  ASSERT_TRUE(frames.frames_after(supervisor, 0, 5, 20s));
  const pid_t worker = supervisor.worker_pid();
  camera->kill9();
  camera.reset();
  ASSERT_TRUE(wait_until([&] { return supervisor.state() != CameraState::Streaming; }, 10s));
  auto v = supervisor.get_feature("ExposureTime", 5s);
  ASSERT_TRUE(is_error(v));
  EXPECT_EQ(error_of(v).code, FeatureErrorCode::Unavailable) << error_of(v).message;
  camera = start_camera(serial, args);
  REQUIRE_CAMERA(camera);
  // A restarted fake camera numbers its frames from the start again: a new session.
  frames.ids.clear();
  ASSERT_TRUE(frames.frames_after(supervisor, frames.last_session, 5, 20s));
  // The worker's counters come in its status messages, which may follow its first frames.
  EXPECT_TRUE(wait_until([&] { return supervisor.status().counters.reconnects >= 1; }, 5s));
  const CameraStatus st = supervisor.status();
  EXPECT_EQ(supervisor.worker_pid(), worker) << "the same worker reconnected";
  EXPECT_EQ(st.counters.worker_crashes, 0u);
  EXPECT_EQ(st.counters.losses, 1u);
  EXPECT_EQ(st.counters.reconnects, 1u);
  EXPECT_EQ(st.session, 2u);
  // (Whether an open failed meanwhile depends on timing: a camera back within the worker's
  // discovery wait is opened at the first attempt.)
}

TEST_F(CameraWorkerTest, NoWorkerCommandIsAnErrorNotACrashLoopOfTheDaemon) {
  LogCapture log;
  SupervisorOptions o = worker_options(log.fn());
  o.worker_command = {"/nonexistent/polard", "--camera-worker"};
  CameraSupervisor supervisor(small_config("NoSuchSerial"), o);
  supervisor.start();
  ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.worker_crashes >= 2; }, 10s));
  EXPECT_NE(supervisor.status().last_error.find("exited with status 127"), std::string::npos)
      << supervisor.status().last_error;
  auto v = supervisor.get_feature("ExposureTime", 5s);
  ASSERT_TRUE(is_error(v));
  EXPECT_EQ(error_of(v).code, FeatureErrorCode::Unavailable);
  const auto start = Clock::now();
  supervisor.stop();
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 5.0);
}

} // namespace
} // namespace polar::camera
