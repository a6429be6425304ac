// The camera supervisor against real polar-fake-camera processes (GigE Vision on
// loopback): open by serial, frames with correct metadata and bit-exact content, feature
// get/set, loss by SIGKILL and by a stall, reconnection without leaks, packet loss.
//
// Only one fake camera can serve on 127.0.0.1 at a time (GVCP port 3956), machine-wide;
// a start waits for the port when another test holds it, and skips after a minute.
#include <gtest/gtest.h>

#include "fake_camera_fixture.h"

#include <csignal>
#include <future>

namespace polar::camera {
namespace {

TEST_F(CameraSupervisorTest, StreamsFramesWithTheMetadataOfTheCamera) {
  const std::string serial = unique_serial("CS");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  CameraConfig config = small_config(serial);
  config.offset_x = 3; // odd offsets shift the mosaic phase
  config.offset_y = 2;
  config.exposure_us = 5000;
  config.gain_db = 1.5;
  config.frame_rate = 25; // the camera starts at 20
  LogCapture log;
  CameraSupervisor supervisor(config, options(log.fn(), 8));
  supervisor.start();

  FrameChecker checker;
  RawFrame f;
  std::uint64_t last_index = 0, last_sequence = 0, last_timestamp = 0;
  int consecutive = 0;
  constexpr int kFrames = 15;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(next(supervisor, f)) << "frame " << i << ", state " << camera_state_name(supervisor.state())
                                     << ", last error " << supervisor.status().last_error;
    const FrameGeometry &g = f.geometry;
    EXPECT_EQ(g.width, 320);
    EXPECT_EQ(g.height, 240);
    EXPECT_EQ(g.offset_x, 3);
    EXPECT_EQ(g.offset_y, 2);
    ASSERT_NE(g.format, nullptr);
    EXPECT_EQ(g.format->name, "Mono12p");
    EXPECT_EQ(g.phase, MosaicPhase::for_region(3, 2, 320, 240));
    EXPECT_EQ(g.phase, (MosaicPhase{1, 0}));
    EXPECT_EQ(f.data.size(), image_bytes(*g.format, 320, 240));
    EXPECT_DOUBLE_EQ(f.exposure_us, 5000.0);
    EXPECT_NEAR(f.gain_db, 1.5, 1e-9);
    EXPECT_EQ(f.session, 1u);
    EXPECT_EQ(f.sequence, last_sequence + 1);
    last_sequence = f.sequence;
    const std::uint64_t index = *fake_camera::first_index_for_frame_id(f.frame_id);
    if (i > 0) {
      EXPECT_GT(index, last_index);
      EXPECT_GT(f.timestamp_ns, last_timestamp);
      consecutive += index == last_index + 1;
    }
    last_index = index;
    last_timestamp = f.timestamp_ns;
    const auto now_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count();
    EXPECT_NEAR(double(f.host_timestamp_ns), double(now_ns), 10e9);
    EXPECT_EQ(checker.mismatch(f), "");
  }
  EXPECT_GE(consecutive, kFrames / 2) << "frames should mostly arrive without gaps";

  const CameraStatus st = supervisor.status();
  EXPECT_EQ(st.state, CameraState::Streaming);
  ASSERT_TRUE(st.info);
  EXPECT_EQ(st.info->serial, serial);
  EXPECT_EQ(st.info->vendor, "polard");
  EXPECT_EQ(st.info->model, "PolarFake IMX250MZR");
  EXPECT_EQ(st.info->device_id, "Aravis-Fake-" + serial);
  EXPECT_EQ(st.info->sensor_width, 2448);
  EXPECT_EQ(st.info->sensor_height, 2048);
  EXPECT_GT(st.info->packet_size, 0u);
  ASSERT_TRUE(st.temperature_c);
  EXPECT_GT(*st.temperature_c, 20.0);
  EXPECT_LT(*st.temperature_c, 60.0);
  EXPECT_GE(st.counters.frames_good, std::uint64_t(kFrames));
  EXPECT_EQ(st.counters.losses, 0u);
  EXPECT_EQ(st.session, 1u);
  EXPECT_NEAR(st.frame_rate, 25.0, 0.01);
  supervisor.stop();
  EXPECT_EQ(supervisor.state(), CameraState::Idle);
  EXPECT_LE(log.size(), 6u) << "a healthy start logs a few lines, not one per frame";
}

TEST_F(CameraSupervisorTest, OpenErrorsNameWhatIsWrong) {
  const std::string serial = unique_serial("CE");
  auto camera = start_camera(serial, {});
  REQUIRE_CAMERA(camera);
  const LogFn quiet = kQuiet;

  CameraConfig missing;
  missing.serial = "NoSuchSerial";
  auto r = AravisCamera::open(missing, quiet);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("no camera with serial 'NoSuchSerial'"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find(serial + " (Aravis-Fake-" + serial + ")"), std::string::npos)
      << "the error lists the cameras present: " << r.message();

  // Values outside what the camera accepts: the error names the key, the value and the range.
  const struct {
    void (*change)(CameraConfig &);
    std::vector<std::string> expected;
  } bad_values[] = {
      {[](CameraConfig &c) { c.width = 5000; }, {"[camera] width=5000", "Width", "16..2448 in steps of 4"}},
      {[](CameraConfig &c) { c.exposure_us = 5e6; }, {"[camera] exposure_us=5000000: ExposureTime", "20..1000000 us"}},
      {[](CameraConfig &c) { c.packet_size = 20000; }, {"[camera] packet_size=20000", "576..16404"}},
  };
  for (const auto &bad : bad_values) {
    CameraConfig config = small_config(serial);
    bad.change(config);
    r = AravisCamera::open(config, quiet);
    ASSERT_FALSE(r.ok()) << bad.expected.front();
    for (const auto &text : bad.expected)
      EXPECT_NE(r.message().find(text), std::string::npos) << r.message();
  }

  // And a good one opens, with values read back from the camera.
  CameraConfig good = small_config(serial);
  good.offset_x = 1;
  good.reverse_y = true;
  good.packet_size = 1500;
  r = AravisCamera::open(good, quiet);
  ASSERT_TRUE(r.ok()) << r.message();
  const FrameGeometry &g = (*r)->geometry();
  EXPECT_EQ(g.width, 320);
  EXPECT_EQ(g.offset_x, 1);
  EXPECT_TRUE(g.reverse_y);
  EXPECT_EQ(g.phase, MosaicPhase::for_region(1, 0, 320, 240, false, true));
  EXPECT_EQ((*r)->info().packet_size, 1500u);
  EXPECT_EQ((*r)->payload_bytes(), image_bytes(*g.format, 320, 240));
}

TEST_F(CameraSupervisorTest, FeaturesAreValidatedAndChangedOnTheRunningCamera) {
  const std::string serial = unique_serial("CF");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  CameraSupervisor supervisor(small_config(serial), options(kQuiet));
  supervisor.start();
  FrameChecker checker;
  RawFrame f;
  ASSERT_TRUE(next(supervisor, f)) << supervisor.status().last_error;

  auto exposure = supervisor.get_feature("ExposureTime", 5s);
  ASSERT_FALSE(is_error(exposure)) << error_of(exposure).message;
  EXPECT_DOUBLE_EQ(std::get<double>(value_of(exposure)), 10000.0);

  auto set = supervisor.set_feature("ExposureTime", FeatureValue(std::int64_t(2500)), 5s);
  ASSERT_FALSE(is_error(set)) << error_of(set).message;
  EXPECT_DOUBLE_EQ(std::get<double>(value_of(set)), 2500.0);

  auto bad = supervisor.set_feature("Width", FeatureValue(std::int64_t(33)), 5s);
  ASSERT_TRUE(is_error(bad));
  EXPECT_EQ(error_of(bad).code, FeatureErrorCode::InvalidValue);
  EXPECT_NE(error_of(bad).message.find("steps of 4"), std::string::npos) << error_of(bad).message;
  auto unknown = supervisor.set_feature("DeviceReset", FeatureValue(true), 5s);
  ASSERT_TRUE(is_error(unknown));
  EXPECT_EQ(error_of(unknown).code, FeatureErrorCode::UnknownFeature);
  EXPECT_NE(error_of(unknown).message.find("ExposureTime, Gain"), std::string::npos);
  auto wrong_type = supervisor.set_feature("ReverseX", FeatureValue(std::string("yes")), 5s);
  ASSERT_TRUE(is_error(wrong_type));
  EXPECT_EQ(error_of(wrong_type).code, FeatureErrorCode::InvalidValue);

  // Geometry changes while streaming: acquisition is restarted with the new window.
  for (const auto &[name, value] :
       std::vector<std::pair<std::string, FeatureValue>>{{"Width", std::int64_t(256)},
                                                         {"OffsetX", std::int64_t(5)},
                                                         {"PixelFormat", std::string("PolarizeMono8")},
                                                         {"ReverseX", true}}) {
    auto r = supervisor.set_feature(name, value, 10s);
    ASSERT_FALSE(is_error(r)) << name << ": " << error_of(r).message;
  }
  EXPECT_EQ(supervisor.state(), CameraState::Streaming);
  // Frames of the new geometry arrive (older ones may still be queued).
  bool found = false;
  for (int i = 0; i < 60 && !found; ++i) {
    ASSERT_TRUE(next(supervisor, f));
    found = f.geometry.width == 256 && f.geometry.reverse_x && f.geometry.format->name == "PolarizeMono8";
  }
  ASSERT_TRUE(found);
  EXPECT_EQ(f.geometry.offset_x, 5);
  EXPECT_EQ(f.geometry.phase, MosaicPhase::for_region(5, 0, 256, 240, true, false));
  EXPECT_DOUBLE_EQ(f.exposure_us, 2500.0);
  EXPECT_EQ(f.data.size(), 256u * 240u);
  EXPECT_EQ(checker.mismatch(f), "");
  EXPECT_EQ(supervisor.status().counters.losses, 0u);

  // A reload reopens the camera with the new config, without counting a loss.
  CameraConfig reloaded = small_config(serial);
  reloaded.width = 160;
  reloaded.height = 120;
  reloaded.serial = "Other"; // cannot change: ignored (and logged)
  supervisor.reconfigure(reloaded);
  found = false;
  for (int i = 0; i < 100 && !found; ++i) {
    ASSERT_TRUE(next(supervisor, f)) << supervisor.status().last_error;
    found = f.session == 2;
  }
  ASSERT_TRUE(found);
  EXPECT_EQ(f.geometry.width, 160);
  EXPECT_EQ(f.geometry.height, 120);
  EXPECT_EQ(f.geometry.format->name, "Mono12p");
  // A reload re-applies what the config sets, and the flips' default of false; what it
  // leaves unset keeps the camera's value.
  EXPECT_FALSE(f.geometry.reverse_x);
  EXPECT_DOUBLE_EQ(f.exposure_us, 2500.0);
  EXPECT_EQ(checker.mismatch(f), "");
  EXPECT_EQ(supervisor.status().counters.losses, 0u);
  EXPECT_EQ(supervisor.status().counters.reconnects, 0u);

  auto values = std::make_shared<std::promise<FeatureResult<NamedFeatureValues>>>();
  supervisor.get_features({"Width", "PixelFormat", "ReverseX"},
                          [values](FeatureResult<NamedFeatureValues> r) { values->set_value(std::move(r)); });
  auto got = values->get_future().get();
  ASSERT_FALSE(is_error(got));
  ASSERT_EQ(value_of(got).size(), 3u);
  EXPECT_EQ(value_of(got)[0].first, "Width");
  EXPECT_EQ(std::get<std::int64_t>(value_of(got)[0].second), 160);
  EXPECT_EQ(std::get<std::string>(value_of(got)[1].second), "Mono12p");
  EXPECT_FALSE(std::get<bool>(value_of(got)[2].second));
}

TEST_F(CameraSupervisorTest, ResumesAfterTheCameraIsKilledAndRestarted) {
  const std::string serial = unique_serial("CK");
  const std::vector<std::string> args = {"--fps", "20"};
  auto camera = start_camera(serial, args);
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraConfig config = small_config(serial);
  config.reconnect_max_backoff_s = 1.0;
  CameraSupervisor supervisor(config, options(log.fn()));
  supervisor.start();
  FrameChecker checker;
  RawFrame f;
  ASSERT_TRUE(next(supervisor, f)) << supervisor.status().last_error;

  constexpr int kCycles = 3;
  int fds_after_first = -1, threads_after_first = -1;
  for (int cycle = 1; cycle <= kCycles; ++cycle) {
    camera->kill9();
    camera.reset();
    const auto killed = Clock::now();
    ASSERT_TRUE(wait_until([&] { return supervisor.state() != CameraState::Streaming; }, 10s));
    const double detect_s = std::chrono::duration<double>(Clock::now() - killed).count();
    // While the camera is away, requests are answered at once.
    auto busy = supervisor.set_feature("ExposureTime", FeatureValue(1000.0), 5s);
    ASSERT_TRUE(is_error(busy));
    EXPECT_EQ(error_of(busy).code, FeatureErrorCode::Unavailable);
    std::this_thread::sleep_for(500ms); // a failed attempt or two

    camera = start_camera(serial, args);
    REQUIRE_CAMERA(camera);
    const auto restarted = Clock::now();
    // Drain frames of the old session, wait for one of the new.
    ASSERT_TRUE(next_of_session(supervisor, f, std::uint64_t(cycle + 1))) << "cycle " << cycle << ": state " << camera_state_name(supervisor.state()) << ", "
                         << supervisor.status().last_error;
    const double resume_s = std::chrono::duration<double>(Clock::now() - restarted).count();
    std::printf("cycle %d: loss detected after %.2f s, first frame %.2f s after the restart, outage %.2f s\n", cycle,
                detect_s, resume_s, supervisor.status().last_outage_s);
    EXPECT_LT(resume_s, 8.0) << "the supervisor should resume within a few seconds of the camera's return";
    EXPECT_EQ(checker.mismatch(f), "");
    EXPECT_EQ(f.geometry.width, 320);

    // Let the dead session's teardown finish, then compare resources.
    ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.pending_teardowns == 0; }, 30s));
    std::this_thread::sleep_for(200ms);
    if (cycle == 1) {
      fds_after_first = open_fds();
      threads_after_first = threads();
    }
  }
  EXPECT_EQ(open_fds(), fds_after_first) << "file descriptors leak across reconnects";
  EXPECT_EQ(threads(), threads_after_first) << "threads leak across reconnects";
  const CameraStatus st = supervisor.status();
  EXPECT_EQ(st.counters.losses, std::uint64_t(kCycles));
  EXPECT_EQ(st.counters.reconnects, std::uint64_t(kCycles));
  EXPECT_EQ(st.session, std::uint64_t(kCycles + 1));
  EXPECT_GT(st.counters.open_failures, 0u);
  EXPECT_EQ(st.state, CameraState::Streaming);
  // No log flood: a bounded number of lines per outage, whatever its length.
  EXPECT_LE(log.size(), std::size_t(4 + kCycles * 10)) << "too many log lines";
}

TEST_F(CameraSupervisorTest, StopsPromptlyWhileTheCameraIsGone) {
  const std::string serial = unique_serial("CP");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraSupervisor supervisor(small_config(serial), options(log.fn()));
  supervisor.start();
  RawFrame f;
  ASSERT_TRUE(next(supervisor, f)) << supervisor.status().last_error;
  camera->kill9();
  ASSERT_TRUE(wait_until([&] { return supervisor.state() == CameraState::Lost; }, 10s));
  const auto t0 = Clock::now();
  supervisor.stop();
  const double stop_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("stop() with the camera gone took %.2f s\n", stop_s);
  EXPECT_LT(stop_s, 5.0) << "a daemon must stop within 5 s";
  EXPECT_EQ(supervisor.state(), CameraState::Idle);
  // The queue is closed: frames it took before the kill (a burst on a loaded machine) can
  // still be read, at most its capacity, and then no more come.
  int left = 0;
  while (left <= 4 && next(supervisor, f, 10ms))
    ++left;
  EXPECT_LE(left, 4) << "the queue is closed";
  EXPECT_FALSE(next(supervisor, f, 10ms)) << "the queue is closed";
  auto refused = supervisor.set_feature("Gain", FeatureValue(1.0), 1s);
  ASSERT_TRUE(is_error(refused));
  EXPECT_EQ(error_of(refused).code, FeatureErrorCode::Unavailable);
}

TEST_F(CameraSupervisorTest, ControlLostEndsTheSessionBeforeTheFrameTimeout) {
  // A camera that restarts at once no longer knows us as its controller: Aravis'
  // heartbeat reports control-lost (within about a second) long before lost_after_s.
  const std::string serial = unique_serial("CC");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  CameraConfig config = small_config(serial);
  config.lost_after_s = 30.0;
  CameraSupervisor supervisor(config, options(kQuiet));
  supervisor.start();
  RawFrame f;
  ASSERT_TRUE(next(supervisor, f)) << supervisor.status().last_error;
  camera->kill9();
  const auto killed = Clock::now();
  camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.losses == 1; }, 20s));
  const double detect_s = std::chrono::duration<double>(Clock::now() - killed).count();
  std::printf("control-lost after a restart detected %.2f s after the kill\n", detect_s);
  EXPECT_NE(supervisor.status().last_error.find("control of the camera was lost"), std::string::npos)
      << supervisor.status().last_error;
  EXPECT_TRUE(next_of_session(supervisor, f, 2)) << supervisor.status().last_error;
}

TEST_F(CameraSupervisorTest, NoLogFloodWhileTheCameraIsAbsent) {
  CameraConfig config = small_config(unique_serial("CA"));
  config.reconnect_max_backoff_s = 0.5;
  LogCapture log;
  CameraSupervisor supervisor(config, options(log.fn()));
  supervisor.start();
  ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.open_failures >= 4; }, 20s));
  const CameraStatus st = supervisor.status();
  EXPECT_TRUE(st.state == CameraState::Lost || st.state == CameraState::Reopening);
  EXPECT_NE(st.last_error.find("no camera with serial"), std::string::npos) << st.last_error;
  // One line for the failure, one per backoff step (0.25 s, then the 0.5 s cap).
  EXPECT_LE(log.size(), 3u);
  auto refused = supervisor.get_feature("Width", 5s);
  ASSERT_TRUE(is_error(refused));
  EXPECT_EQ(error_of(refused).code, FeatureErrorCode::Unavailable);
  EXPECT_NE(error_of(refused).message.find("not connected"), std::string::npos) << error_of(refused).message;
}

TEST_F(CameraSupervisorTest, ASlowConsumerLosesTheOldestFramesNotMemory) {
  const std::string serial = unique_serial("CQ");
  auto camera = start_camera(serial, {"--fps", "40"});
  REQUIRE_CAMERA(camera);
  CameraSupervisor supervisor(small_config(serial), options(kQuiet, 2));
  supervisor.start();
  RawFrame f;
  ASSERT_TRUE(next(supervisor, f)) << supervisor.status().last_error;
  const std::uint64_t first = f.sequence;
  std::this_thread::sleep_for(1500ms); // not reading
  EXPECT_LE(supervisor.queue().size(), 2);
  const CameraStatus st = supervisor.status();
  EXPECT_GT(st.counters.frames_dropped, 10u);
  EXPECT_EQ(st.counters.losses, 0u) << "a slow consumer is not a lost camera";
  ASSERT_TRUE(next(supervisor, f));
  EXPECT_GT(f.sequence, first + st.counters.frames_dropped - 2) << "the queue holds the newest frames";
}

TEST_F(CameraSupervisorTest, StalledCameraIsTreatedAsLostAndReopened) {
  const std::string serial = unique_serial("CT");
  // After 10 frames the camera sends nothing for 3 s (it stays reachable).
  auto camera = start_camera(serial, {"--fps", "20", "--stall-after", "10", "--stall-seconds", "3"});
  REQUIRE_CAMERA(camera);
  LogCapture log;
  CameraSupervisor supervisor(small_config(serial), options(log.fn()));
  supervisor.start();
  RawFrame f;
  ASSERT_TRUE(next(supervisor, f)) << supervisor.status().last_error;
  ASSERT_TRUE(wait_until([&] { return supervisor.status().counters.losses == 1; }, 10s));
  EXPECT_NE(supervisor.status().last_error.find("no good frame for"), std::string::npos)
      << supervisor.status().last_error;
  ASSERT_TRUE(next_of_session(supervisor, f, 2)) << supervisor.status().last_error;
  EXPECT_EQ(supervisor.status().counters.reconnects, 1u);
}

// A frame of a few packets (64x48 Mono12p: 4608 bytes, 4 packets) must stream like a large
// one: a receive buffer sized to one payload holds fewer packets than that once the kernel
// charges each packet's overhead, and every frame would time out.
TEST_F(CameraSupervisorTest, FramesOfAFewPacketsStream) {
  const std::string serial = unique_serial("CW");
  auto camera = start_camera(serial, {"--fps", "20"});
  REQUIRE_CAMERA(camera);
  CameraConfig config = small_config(serial);
  config.width = 64;
  config.height = 48;
  CameraSupervisor supervisor(config, options(kQuiet, 8));
  supervisor.start();
  FrameChecker checker;
  RawFrame f;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(next(supervisor, f)) << "frame " << i << ", state " << camera_state_name(supervisor.state())
                                     << ", last error " << supervisor.status().last_error;
    EXPECT_EQ(f.geometry.width, 64);
    EXPECT_EQ(f.geometry.height, 48);
    EXPECT_EQ(checker.mismatch(f), "");
  }
  const CameraStatus st = supervisor.status();
  EXPECT_EQ(st.counters.losses, 0u) << st.last_error;
  EXPECT_LE(st.counters.frames_incomplete + st.counters.frames_timeout, 2u)
      << "incomplete " << st.counters.frames_incomplete << ", timed out " << st.counters.frames_timeout;
}

TEST_F(CameraSupervisorTest, PacketLossIsCountedAndNeverDelivered) {
  const std::string serial = unique_serial("CL");
  auto camera = start_camera(serial, {"--fps", "30", "--lost-ratio", "0.01"});
  REQUIRE_CAMERA(camera);
  CameraConfig config = small_config(serial);
  config.width = 256;
  config.height = 256;
  config.pixel_format = "Mono8";
  config.packet_size = 1500; // ~45 packets a frame: some frames lose one, some none
  config.lost_after_s = 5.0;
  CameraSupervisor supervisor(config, options(kQuiet, 16));
  supervisor.start();
  FrameChecker checker;
  RawFrame f;
  int delivered = 0, corrupted = 0;
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < 4s || delivered < 10) {
    if (Clock::now() - t0 > 30s)
      break;
    if (!next(supervisor, f, 1s))
      continue;
    ++delivered;
    const std::string why = checker.mismatch(f);
    if (!why.empty()) {
      ++corrupted;
      ADD_FAILURE() << "delivered a corrupted frame: " << why;
    }
  }
  const CameraCounters c = supervisor.status().counters;
  std::printf("packet loss 1%%: %d delivered, %llu good, %llu incomplete, %llu timed out, %llu other\n", delivered,
              (unsigned long long)c.frames_good, (unsigned long long)c.frames_incomplete,
              (unsigned long long)c.frames_timeout, (unsigned long long)c.frames_other);
  EXPECT_GE(delivered, 10);
  EXPECT_EQ(corrupted, 0);
  EXPECT_GT(c.frames_incomplete + c.frames_timeout, 0u) << "1% packet loss must spoil some frames";
  EXPECT_EQ(c.losses, 0u);
}

} // namespace
} // namespace polar::camera
