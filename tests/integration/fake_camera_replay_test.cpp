// polar-fake-camera --replay with real processes: a recording written here with
// RecordingWriter (known codes) is served by the fake camera as its frames, polard opens it
// like any camera and publishes its raw plane, and the published codes are the recorded
// ones, frame for frame, in order (and in loop order). Also: a missing, hostile or
// unservable recording, and options that disagree with it, are refused with the reason.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <array>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "child_process.h"
#include "control_request.h"
#include "received_frame.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "recording/recording_file.h"
#include "../fake-camera/frame_index.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;

// The size the other live tests use: at 64x48, polard finds most frames incomplete and
// reconnects (as it does with the scene at that size; not a replay matter).
constexpr int kWidth = 320, kHeight = 256, kBits = 12;
constexpr std::uint64_t kFrames = 5;

using Codes = std::vector<std::uint16_t>;

// Writes a recording of `frames` frames of random codes (fixed seed; each frame also holds
// the extremes 0 and 4095 and its own number, so that no two frames are alike), recorded
// at 20 fps with `phase`. Returns the codes written.
std::vector<Codes> write_recording(const std::string &path, std::uint64_t frames, MosaicPhase phase,
                                   int width = kWidth, int height = kHeight,
                                   const std::string &pixel_format = "Mono12p", int bits = kBits) {
  recording::RecordingInfo info;
  info.source = "fake_camera_replay_test";
  info.camera_vendor = "polard";
  info.camera_model = "test";
  info.camera_serial = "R3";
  info.pixel_format = pixel_format;
  info.pixel_bits = bits;
  info.width = width;
  info.height = height;
  auto writer = recording::RecordingWriter::create(path, info);
  EXPECT_TRUE(writer.ok()) << writer.message();
  std::vector<Codes> all;
  if (!writer)
    return all;
  std::mt19937 rng(19);
  for (std::uint64_t f = 0; f < frames; ++f) {
    Codes codes(std::size_t(width) * std::size_t(height));
    for (auto &c : codes)
      c = std::uint16_t(rng() % (1u << bits));
    codes[0] = 0;
    codes[1] = std::uint16_t((1u << bits) - 1);
    codes[2] = std::uint16_t(f);
    recording::FrameRecord r;
    r.frame_id = 100 + f;
    r.sequence = 1 + f;
    r.session = 1;
    r.timestamp_ns = 1'000'000'000ull + f * 50'000'000ull;
    r.host_timestamp_ns = 1'700'000'000'000'000'000ull + f * 50'000'000ull; // 20 fps
    r.exposure_us = 5000;
    r.gain_db = 2;
    r.phase = phase;
    EXPECT_TRUE((*writer)->append(r, codes).ok());
    all.push_back(std::move(codes));
  }
  EXPECT_TRUE((*writer)->close(true).ok());
  return all;
}

using Received = test::ReceivedFrame;

// polar-fake-camera with exactly `extra` (start_fake_camera() adds a window and a format,
// which a replay refuses), retried while another fake camera holds the GVCP port (exit 3).
std::unique_ptr<test::ChildProcess> start_replay_camera(const std::string &serial,
                                                        const std::vector<std::string> &extra, std::string &error) {
  std::vector<std::string> argv = {binary("tests/polar-fake-camera"), "--serial", serial};
  argv.insert(argv.end(), extra.begin(), extra.end());
  for (int attempt = 0; attempt < 40; ++attempt) {
    auto camera = std::make_unique<test::ChildProcess>(argv);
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

class FakeCameraReplayTest : public test::LiveDaemonTest {
protected:
  FakeCameraReplayTest() : LiveDaemonTest("polar-replay-test") {}

  void start_replay(const std::string &serial, const std::vector<std::string> &extra) {
    std::string error;
    camera_ = start_replay_camera(serial, extra, error);
    ASSERT_TRUE(camera_) << error;
  }
  void start_daemon(const std::string &serial) {
    std::string error;
    daemon_ = test::start_polard(write_config(serial, "", "raw"), endpoints_, error);
    ASSERT_TRUE(daemon_) << error;
  }
  zmq::socket_t subscribe(const std::string &serial, int timeout_ms = 15000) {
    zmq::socket_t sub(context_, zmq::socket_type::sub);
    sub.set(zmq::sockopt::rcvtimeo, timeout_ms);
    sub.set(zmq::sockopt::subscribe, serial + "/polar");
    sub.connect(endpoints_.publish);
    return sub;
  }
  // Both processes' output so far (for failure messages).
  std::string outputs() {
    camera_->wait_for_output("\x01", 200ms); // reads what is there
    if (daemon_)
      daemon_->wait_for_output("\x01", 200ms);
    return "\ncamera:\n" + camera_->output() + "\npolard:\n" + (daemon_ ? daemon_->output() : "");
  }
  // Checks one published frame against the recording; returns the camera's frame index.
  std::optional<std::uint64_t> check_frame(const Received &r, const std::vector<Codes> &recorded,
                                           fake_camera::FrameIndexUnwrapper &unwrap, MosaicPhase phase,
                                           const std::string &pixel_format = "Mono12p", int bits = kBits) {
    const auto &h = r.header;
    EXPECT_EQ(h.roi().width(), std::uint32_t(kWidth));
    EXPECT_EQ(h.roi().height(), std::uint32_t(kHeight));
    EXPECT_EQ(h.pixel_format(), pixel_format);
    EXPECT_EQ(h.pixel_bits(), std::uint32_t(bits));
    EXPECT_EQ(h.mosaic_phase().dx(), phase.dx);
    EXPECT_EQ(h.mosaic_phase().dy(), phase.dy);
    const auto index = unwrap.index_for(h.frame_id());
    if (!index) {
      ADD_FAILURE() << "frame id " << h.frame_id() << " is not one the fake camera sends";
      return std::nullopt;
    }
    const auto codes = test::raw_plane_codes(r);
    if (!codes) {
      ADD_FAILURE() << "no f32 raw plane of the right size in frame id " << h.frame_id();
      return std::nullopt;
    }
    const Codes &want = recorded[std::size_t(*index % recorded.size())];
    EXPECT_EQ(codes->size(), want.size());
    std::size_t differ = 0, first = 0;
    for (std::size_t k = 0; k < std::min(codes->size(), want.size()); ++k)
      if ((*codes)[k] != want[k] && differ++ == 0)
        first = k;
    EXPECT_EQ(differ, 0u) << "camera frame index " << *index << " (recorded frame " << *index % recorded.size()
                          << "): " << differ << " codes differ, the first at " << first << ": published "
                          << (*codes)[first] << ", recorded " << want[first];
    return index;
  }

  v1::Reply ask(const v1::Request &request) { return test::ask_control(context_, endpoints_.control, request); }
  v1::StatusReply status() { return test::ask_status(context_, endpoints_.control); }

  test::DaemonEndpoints endpoints_;
  zmq::context_t context_{1};
};

// Looping: camera frame index i shows recorded frame i mod N; polard publishes them in order
// with the recorded codes, window, format and mosaic phase.
TEST_F(FakeCameraReplayTest, PublishesTheRecordedCodesInLoopOrder) {
  const MosaicPhase phase{1, 1};
  const std::string path = (dir_ / "loop.h5").string();
  const auto recorded = write_recording(path, kFrames, phase);
  ASSERT_EQ(recorded.size(), kFrames);
  const std::string serial = test::unique_serial("PR", "L");
  start_replay(serial, {"--replay", path});
  ASSERT_FALSE(HasFatalFailure());
  EXPECT_NE(camera_->output().find("replaying " + path + ": 5 frames 320x256 Mono12p, phase"), std::string::npos)
      << camera_->output();
  EXPECT_NE(camera_->output().find("at 20 fps (the recorded rate)"), std::string::npos) << camera_->output();
  start_daemon(serial);
  ASSERT_FALSE(HasFatalFailure());
  auto sub = subscribe(serial);

  fake_camera::FrameIndexUnwrapper unwrap;
  std::optional<std::uint64_t> last;
  std::set<std::uint64_t> recorded_seen;
  bool wrapped = false;
  std::uint64_t last_host_ns = 0;
  std::vector<double> intervals_ms; // between frames of consecutive indices
  for (int n = 0; n < int(3 * kFrames); ++n) {
    auto r = test::receive_frame(sub);
    ASSERT_TRUE(r) << "no frame within 15 s" << outputs();
    const auto index = check_frame(*r, recorded, unwrap, phase);
    ASSERT_TRUE(index);
    if (last) {
      EXPECT_GT(*index, *last) << "published out of order";
      if (*index == *last + 1)
        intervals_ms.push_back(double(r->header.host_timestamp_ns() - last_host_ns) / 1e6);
    }
    last = index;
    last_host_ns = r->header.host_timestamp_ns();
    recorded_seen.insert(*index % kFrames);
    wrapped |= *index >= kFrames;
  }
  EXPECT_EQ(recorded_seen.size(), kFrames) << "every recorded frame was published";
  EXPECT_TRUE(wrapped) << "the replay looped";
  // At the recorded 20 fps (50 ms a frame; the fake camera's default would be 100 ms): the
  // median host interval between consecutive frames (a late frame on a loaded machine goes
  // out a period later, so the mean would drift, the median not).
  ASSERT_GE(intervals_ms.size(), 3u);
  std::nth_element(intervals_ms.begin(), intervals_ms.begin() + std::ptrdiff_t(intervals_ms.size() / 2),
                   intervals_ms.end());
  const double median_ms = intervals_ms[intervals_ms.size() / 2];
  EXPECT_GT(median_ms, 35.0);
  EXPECT_LT(median_ms, 70.0);
}

// A frame-id jump (indices skipped once) is a frame the worker did not read ahead: after
// index 7 (recorded frame 2) the worker holds recorded frames 3, 4, 0, 1; the jump of 9
// makes the next index 17, recorded frame 2 again, which it reads at once, and goes on from
// there, still index mod N.
TEST_F(FakeCameraReplayTest, AFrameIdJumpShowsTheRecordedFrameOfTheNewIndex) {
  const std::string path = (dir_ / "jump.h5").string();
  const auto recorded = write_recording(path, kFrames, MosaicPhase{});
  ASSERT_EQ(recorded.size(), kFrames);
  const std::string serial = test::unique_serial("PR", "J");
  start_replay(serial, {"--replay", path, "--frame-id-jump", "8", "--frame-id-jump-size", "9"});
  ASSERT_FALSE(HasFatalFailure());
  start_daemon(serial);
  ASSERT_FALSE(HasFatalFailure());
  auto sub = subscribe(serial);
  fake_camera::FrameIndexUnwrapper unwrap;
  std::optional<std::uint64_t> last;
  bool jumped = false;
  for (int n = 0; n < 16 && !(jumped && *last >= 22); ++n) {
    auto r = test::receive_frame(sub);
    ASSERT_TRUE(r) << "no frame within 15 s" << outputs();
    const auto index = check_frame(*r, recorded, unwrap, MosaicPhase{});
    ASSERT_TRUE(index);
    if (last) {
      EXPECT_GT(*index, *last);
    }
    jumped |= *index >= 17; // the ninth frame produced is index 8 + 9
    last = index;
  }
  EXPECT_TRUE(jumped) << "no frame after the jump" << outputs();
}

// Record -> replay -> record: polard's own recorder ([record], start_recording) on the
// replayed camera writes a file whose every frame holds the original recording's codes of
// the frame the camera showed (index mod N), with the recorded size, format and phase.
TEST_F(FakeCameraReplayTest, ARecordingOfTheReplayHoldsTheRecordedFrames) {
  const MosaicPhase phase{1, 0};
  const std::string path = (dir_ / "original.h5").string();
  const auto recorded = write_recording(path, kFrames, phase);
  ASSERT_EQ(recorded.size(), kFrames);
  const std::string serial = test::unique_serial("PR", "R");
  start_replay(serial, {"--replay", path});
  ASSERT_FALSE(HasFatalFailure());
  const fs::path rec_dir = dir_ / "rec";
  fs::create_directories(rec_dir);
  std::string error;
  daemon_ = test::start_polard(write_config(serial, "[record]\ndirectory = " + rec_dir.string() + "\n", "raw"),
                               endpoints_, error);
  ASSERT_TRUE(daemon_) << error;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while ((status().state() != v1::CAMERA_STATE_STREAMING || status().frames_received() < 3) &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(100ms);
  ASSERT_EQ(status().state(), v1::CAMERA_STATE_STREAMING) << outputs();

  constexpr std::uint64_t kAgain = 8;
  v1::Request start;
  start.set_request_id(2);
  start.mutable_start_recording()->set_name("again.h5");
  start.mutable_start_recording()->set_max_frames(kAgain);
  const v1::Reply started = ask(start);
  ASSERT_FALSE(started.has_error()) << started.error().message();
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (status().recording().active() && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(100ms);
  ASSERT_FALSE(status().recording().active()) << outputs();

  auto again = recording::RecordingReader::open((rec_dir / "again.h5").string());
  ASSERT_TRUE(again.ok()) << again.message();
  const auto &info = (*again)->info();
  EXPECT_EQ(info.width, kWidth);
  EXPECT_EQ(info.height, kHeight);
  EXPECT_EQ(info.pixel_format, "Mono12p");
  EXPECT_EQ(info.pixel_bits, kBits);
  ASSERT_EQ((*again)->frames(), kAgain);
  fake_camera::FrameIndexUnwrapper unwrap;
  Codes codes;
  for (std::uint64_t i = 0; i < kAgain; ++i) {
    auto r = (*again)->record(i);
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_EQ(r->phase, phase);
    const auto index = unwrap.index_for(r->frame_id);
    ASSERT_TRUE(index) << "frame id " << r->frame_id;
    ASSERT_TRUE((*again)->read_codes(i, codes).ok());
    EXPECT_TRUE(codes == recorded[std::size_t(*index % kFrames)])
        << "frame " << i << " (camera index " << *index << ", recorded frame " << *index % kFrames << ")";
  }
}

// Every packing the camera offers comes back as the recorded codes (8, 10 and 16 bits, the
// GigE Vision 12-bit packing and a vendor's polarized code), each frame in order.
TEST_F(FakeCameraReplayTest, EveryPackingPublishesTheRecordedCodes) {
  const std::vector<std::pair<std::string, int>> formats = {
      {"Mono8", 8}, {"Mono10p", 10}, {"Mono12Packed", 12}, {"Mono16", 16}, {"PolarizeMono12p", 12}};
  for (const auto &[format, bits] : formats) {
    SCOPED_TRACE(format);
    const std::string path = (dir_ / (format + ".h5")).string();
    const auto recorded = write_recording(path, 2, MosaicPhase{0, 1}, kWidth, kHeight, format, bits);
    ASSERT_EQ(recorded.size(), 2u);
    const std::string serial = test::unique_serial("PR", "F");
    start_replay(serial, {"--replay", path});
    ASSERT_FALSE(HasFatalFailure());
    start_daemon(serial);
    ASSERT_FALSE(HasFatalFailure());
    auto sub = subscribe(serial);
    fake_camera::FrameIndexUnwrapper unwrap;
    std::optional<std::uint64_t> last;
    for (int n = 0; n < 3; ++n) {
      auto r = test::receive_frame(sub);
      ASSERT_TRUE(r) << "no frame within 15 s" << outputs();
      const auto index = check_frame(*r, recorded, unwrap, MosaicPhase{0, 1}, format, bits);
      ASSERT_TRUE(index);
      if (last) {
        EXPECT_GT(*index, *last);
      }
      last = index;
    }
    daemon_.reset();
    camera_.reset();
  }
}

// A client that changes the window (polard's [camera] width) gets black frames, and the
// camera says why, naming the feature, its value and the recording's.
TEST_F(FakeCameraReplayTest, AClientChangingTheWindowIsToldTheRecordedOne) {
  const std::string path = (dir_ / "window.h5").string();
  ASSERT_EQ(write_recording(path, 2, MosaicPhase{}).size(), 2u);
  const std::string serial = test::unique_serial("PR", "W");
  start_replay(serial, {"--replay", path});
  ASSERT_FALSE(HasFatalFailure());
  const fs::path config = dir_ / (serial + ".conf");
  std::ofstream(config) << "[camera]\nserial = " << serial
                        << "\nwidth = 160\n[demosaic]\nmethod = bilinear\nthreads = 1\n"
                           "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = raw\n"
                           "[control]\nendpoint = tcp://127.0.0.1:*\n";
  std::string error;
  daemon_ = test::start_polard(config.string(), endpoints_, error);
  ASSERT_TRUE(daemon_) << error;
  EXPECT_TRUE(camera_->wait_for_output("replay of '" + path + "': Width is 160, the recording's is 320", 20s))
      << outputs();
}

// Once: the recorded frames 0..N-1 in order, then nothing; the camera says it ended. polard
// starts first (it waits for its camera), so that the subscriber is there for frame 0.
TEST_F(FakeCameraReplayTest, OnceServesEachRecordedFrameThenStops) {
  const MosaicPhase phase{0, 0};
  const std::string path = (dir_ / "once.h5").string();
  const auto recorded = write_recording(path, kFrames, phase);
  ASSERT_EQ(recorded.size(), kFrames);
  const std::string serial = test::unique_serial("PR", "O");
  start_daemon(serial);
  ASSERT_FALSE(HasFatalFailure());
  auto sub = subscribe(serial, 20000);
  std::this_thread::sleep_for(300ms); // the subscription reaches polard
  start_replay(serial, {"--replay", path, "--replay-once", "--fps", "5"});
  ASSERT_FALSE(HasFatalFailure());

  fake_camera::FrameIndexUnwrapper unwrap;
  for (std::uint64_t f = 0; f < kFrames; ++f) {
    auto r = test::receive_frame(sub);
    ASSERT_TRUE(r) << "frame " << f << " did not come" << outputs();
    const auto index = check_frame(*r, recorded, unwrap, phase);
    ASSERT_TRUE(index);
    EXPECT_EQ(*index, f) << "each recorded frame once, in order";
  }
  EXPECT_TRUE(camera_->wait_for_output("replay of " + path + " ended after 5 frames", 5s)) << camera_->output();
  sub.set(zmq::sockopt::rcvtimeo, 1500);
  EXPECT_FALSE(test::receive_frame(sub)) << "a frame after the end of a --replay-once";
}

class FakeCameraReplayRefusalTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-replay-refusal-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Runs the fake camera to its exit (it must refuse before serving).
  test::CommandResult run(const std::vector<std::string> &extra) {
    std::vector<std::string> argv = {binary("tests/polar-fake-camera"), "--serial", "PRX"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return test::run_command(argv, 30s);
  }
  fs::path dir_;
};

TEST_F(FakeCameraReplayRefusalTest, MissingFileIsABadOption) {
  const std::string path = (dir_ / "absent.h5").string();
  const auto r = run({"--replay", path});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("option --replay: recording '" + path + "'"), std::string::npos) << r.out;
}

TEST_F(FakeCameraReplayRefusalTest, HostileFilesAreBadOptions) {
  // Not HDF5 at all.
  const std::string garbage = (dir_ / "garbage.h5").string();
  std::ofstream(garbage) << std::string(4096, 'x');
  auto r = run({"--replay", garbage});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("option --replay: recording '" + garbage + "'"), std::string::npos) << r.out;

  // HDF5 but the file cut in half (a copy of a good recording, truncated).
  const std::string good = (dir_ / "good.h5").string();
  ASSERT_EQ(write_recording(good, 3, MosaicPhase{}).size(), 3u);
  const std::string cut = (dir_ / "cut.h5").string();
  fs::copy_file(good, cut);
  fs::resize_file(cut, fs::file_size(cut) / 2);
  r = run({"--replay", cut});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("option --replay: recording '" + cut + "'"), std::string::npos) << r.out;

  // A size ArvGvFakeCamera cannot serve (width not a multiple of 4).
  const std::string odd = (dir_ / "odd.h5").string();
  ASSERT_EQ(write_recording(odd, 1, MosaicPhase{}, 30, 8).size(), 1u);
  r = run({"--replay", odd});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("size 30x8 cannot be served"), std::string::npos) << r.out;
}

TEST_F(FakeCameraReplayRefusalTest, OptionsThatDisagreeWithTheRecordingAreRefused) {
  const std::string path = (dir_ / "rec.h5").string();
  ASSERT_EQ(write_recording(path, 2, MosaicPhase{}).size(), 2u);
  auto r = run({"--replay", path, "--width", "640", "--height", "480"});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("differ from the replayed recording's 320x256 Mono12p"), std::string::npos) << r.out;
  r = run({"--replay", path, "--pixel-format", "Mono8"});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("option --pixel-format Mono8 differs"), std::string::npos) << r.out;
  r = run({"--replay", path, "--scene", "spheres"});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("option --scene has no effect with --replay"), std::string::npos) << r.out;
  r = run({"--replay", path, "--replay-rate", "recorded", "--fps", "5"});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("give one rate, not both"), std::string::npos) << r.out;
  r = run({"--replay-once"});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("option --replay-once needs --replay FILE"), std::string::npos) << r.out;
  // One frame: no recorded rate to replay at.
  const std::string single = (dir_ / "single.h5").string();
  ASSERT_EQ(write_recording(single, 1, MosaicPhase{}).size(), 1u);
  r = run({"--replay", single, "--replay-rate", "recorded"});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("has no recorded rate"), std::string::npos) << r.out;
}

} // namespace
} // namespace polar
