// polard's own recorder (issue 19; pipeline/frame_recording.h) with real processes: the fake
// camera faster than polard's PFADN pool (1 thread) under overload = latest, so the pipeline
// skips frames while the recorder, on the camera's frame tap, must still get every one: the
// recorded sequences are consecutive (every frame polard received is in the file), and the
// camera's frame ids follow each other but where the file says frames were lost upstream
// (a loaded machine drops packets; each such loss is a row of /losses and the next frame's
// lost_before, never silent; on a quiet machine there are none).
// Then what a request may not do: paths, an existing file, a second recording, a bad
// compression, no [record] directory (after a reload that removes it), a stop with none
// running; and polarctl record --on-daemon end to end.
#include <array>
#include <chrono>
#include <csignal>
#include <optional>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "child_process.h"
#include "control_request.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "recording/recording_file.h"
#include "../fake-camera/frame_index.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

class DaemonRecordingTest : public test::LiveDaemonTest {
protected:
  DaemonRecordingTest() : LiveDaemonTest("polard-recording") {}

  // 1024x768 Mono12p at 20 fps, pre-rendered; PFADN on one worker takes several camera
  // periods a frame here, so overload = latest skips.
  void start(bool with_directory = true) {
    serial_ = test::unique_serial("PR", "C");
    start_camera(serial_, {"--fps", "20", "--width", "1024", "--height", "768", "--prerender", "4"});
    ASSERT_FALSE(HasFatalFailure());
    rec_dir_ = dir_ / "rec";
    fs::create_directories(rec_dir_);
    config_ = dir_ / (serial_ + ".conf");
    write(with_directory);
    std::string error;
    daemon_ = test::start_polard(config_.string(), endpoints_, error);
    ASSERT_TRUE(daemon_) << error;
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    // Streaming, and frames came (the recorder takes their size from the camera's status).
    while ((status().state() != v1::CAMERA_STATE_STREAMING || status().frames_received() < 3) &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(100ms);
    ASSERT_EQ(status().state(), v1::CAMERA_STATE_STREAMING) << daemon_->output();
  }

  void write(bool with_directory) {
    std::ofstream(config_) << "[camera]\nserial = " << serial_
                           << "\n[demosaic]\nmethod = pfadn\nthreads = 1\n"
                              "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = intensity\n"
                              "[control]\nendpoint = tcp://127.0.0.1:*\n[record]\nqueue_frames = 64\n"
                           << (with_directory ? "directory = " + rec_dir_.string() + "\n" : std::string());
  }

  v1::Reply ask(const v1::Request &request) { return test::ask_control(context_, endpoints_.control, request); }
  v1::StatusReply status() { return test::ask_status(context_, endpoints_.control); }

  v1::Reply start_recording(const std::string &name, std::uint64_t max_frames, const std::string &compression = "") {
    v1::Request r;
    r.set_request_id(2);
    r.mutable_start_recording()->set_name(name);
    r.mutable_start_recording()->set_max_frames(max_frames);
    r.mutable_start_recording()->set_compression(compression);
    return ask(r);
  }

  v1::Reply stop_recording() {
    v1::Request r;
    r.set_request_id(3);
    r.mutable_stop_recording();
    return ask(r);
  }

  // Status until the recording is no longer active (or the timeout).
  v1::RecordingStatus wait_for_end(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    v1::RecordingStatus r;
    do {
      r = status().recording();
      if (!r.active())
        break;
      std::this_thread::sleep_for(100ms);
    } while (std::chrono::steady_clock::now() < deadline);
    return r;
  }

  std::string serial_;
  fs::path rec_dir_, config_;
  test::DaemonEndpoints endpoints_;
  zmq::context_t context_{1};
};

void expect_error(const v1::Reply &reply, v1::ErrorCode code, const std::string &field, const std::string &text) {
  ASSERT_TRUE(reply.has_error()) << "no error";
  EXPECT_EQ(reply.error().code(), code) << reply.error().message();
  EXPECT_EQ(reply.error().field(), field) << reply.error().message();
  EXPECT_NE(reply.error().message().find(text), std::string::npos) << reply.error().message();
}

TEST_F(DaemonRecordingTest, RecordsEveryCameraFrameWhileThePipelineSkips) {
  ASSERT_NO_FATAL_FAILURE(start());
  constexpr std::uint64_t kFrames = 60;
  const auto started = start_recording("run.h5", kFrames);
  ASSERT_TRUE(started.has_start_recording()) << started.error().message();
  EXPECT_TRUE(started.start_recording().recording().active());
  EXPECT_EQ(started.start_recording().recording().file(), (rec_dir_ / "run.h5").string());
  const auto before = status();
  EXPECT_TRUE(before.has_recording()) << "status shows the recording";

  const auto end = wait_for_end(30s);
  ASSERT_FALSE(end.active()) << "the recording did not end";
  EXPECT_EQ(end.ended_by(), "max_frames");
  EXPECT_EQ(end.error(), "");
  EXPECT_EQ(end.frames_written(), kFrames);
  const auto after = status();
  EXPECT_GT(after.drops().skipped_frames(), 0u) << "the pipeline did not skip: the test shows nothing";

  auto reader = recording::RecordingReader::open((rec_dir_ / "run.h5").string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  const auto &r = **reader;
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.frames(), kFrames);
  EXPECT_EQ(r.frames_lost(), end.frames_lost());
  std::uint64_t in_rows = 0;
  for (const auto &loss : r.losses()) {
    EXPECT_EQ(loss.cause, recording::LossCause::SequenceGap)
        << "only upstream losses: the writer kept up, and the tap saw every frame polard received";
    in_rows += loss.count;
  }
  EXPECT_EQ(in_rows, r.frames_lost());
  EXPECT_LE(r.frames_lost(), kFrames / 4) << "the camera lost most frames: the machine is too loaded to tell";
  std::uint64_t jumped = 0, lost_before = 0;
  EXPECT_EQ(r.info().source, "polard");
  EXPECT_EQ(r.info().width, 1024);
  EXPECT_EQ(r.info().height, 768);
  EXPECT_EQ(r.info().pixel_format, "Mono12p");
  EXPECT_EQ(r.info().pixel_bits, 12);
  EXPECT_EQ(r.info().camera_serial, serial_);
  EXPECT_NE(r.info().config.find("[record]"), std::string::npos) << "the config is kept";
  fake_camera::FrameIndexUnwrapper unwrap;
  std::uint64_t last_sequence = 0, last_index = 0;
  std::vector<std::uint16_t> codes;
  for (std::uint64_t i = 0; i < r.frames(); ++i) {
    auto rec = r.record(i);
    ASSERT_TRUE(rec.ok()) << rec.message();
    const auto index = unwrap.index_for(rec->frame_id);
    ASSERT_TRUE(index.has_value());
    if (i > 0) {
      EXPECT_EQ(rec->sequence, last_sequence + 1) << "frame " << i << ": every frame polard received is recorded";
      jumped += *index - last_index - 1;
    }
    lost_before += rec->lost_before;
    last_sequence = rec->sequence;
    last_index = *index;
    ASSERT_TRUE(r.read_codes(i, codes).ok());
    std::uint16_t high = 0;
    for (auto c : codes)
      high = std::max(high, c);
    EXPECT_LE(high, 4095);
    EXPECT_GT(high, 0) << "frame " << i << " is black";
  }
  EXPECT_EQ(end.first_sequence(), r.record(0)->sequence);
  const auto text = test::run_command({test::binary("client/polarctl"), "status", "--endpoint", endpoints_.control}, 20s);
  EXPECT_NE(text.out.find("recording   ended (max_frames): " + (rec_dir_ / "run.h5").string() + ", 60 frames written"),
            std::string::npos)
      << text.out;
  // Every camera frame missing between the recorded ones is counted in the file (upstream losses
  // are attributed when the end thread sees the camera's counters, a frame or two after the gap,
  // or as a last row after the last frame: compared in sum).
  EXPECT_LE(jumped, r.frames_lost());
  EXPECT_LE(lost_before, r.frames_lost());
}

TEST_F(DaemonRecordingTest, RequestsThatMayNotBeAreRefusedNamingWhy) {
  ASSERT_NO_FATAL_FAILURE(start());
  // Paths are refused before the daemon sees them (the shape check).
  for (const char *bad : {"../escape.h5", "/tmp/abs.h5", "sub/x.h5", ".hidden.h5", "x.txt", ".."})
    expect_error(start_recording(bad, 1), v1::ERROR_CODE_BAD_REQUEST, "start_recording.name", "accepted: a file name");
  expect_error(start_recording("z.h5", 1, "zstd"), v1::ERROR_CODE_INVALID_VALUE, "start_recording.compression",
               "accepted:");
  expect_error(stop_recording(), v1::ERROR_CODE_UNAVAILABLE, "stop_recording", "no recording is running");
  std::ofstream(rec_dir_ / "exists.h5") << "not a recording";
  expect_error(start_recording("exists.h5", 1), v1::ERROR_CODE_INVALID_VALUE, "start_recording.name",
               "exists already");
  EXPECT_EQ(fs::file_size(rec_dir_ / "exists.h5"), 15u) << "never overwritten";

  // One at a time; a stop ends it with the final figures and a complete file.
  const auto running = start_recording("long.h5", 0, "deflate");
  ASSERT_TRUE(running.has_start_recording()) << running.error().message();
  EXPECT_EQ(running.start_recording().recording().compression(), "deflate:1");
  expect_error(start_recording("second.h5", 1), v1::ERROR_CODE_BUSY, "start_recording", "one at a time");
  EXPECT_FALSE(fs::exists(rec_dir_ / "second.h5"));
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (status().recording().frames_written() < 5 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(100ms);
  const auto stopped = stop_recording();
  ASSERT_TRUE(stopped.has_stop_recording()) << stopped.error().message();
  EXPECT_EQ(stopped.stop_recording().recording().ended_by(), "stopped");
  // Writing the queued frames may outlast the request: then the end shows in status.
  const auto final_status = stopped.stop_recording().recording().active() ? wait_for_end(30s)
                                                                           : stopped.stop_recording().recording();
  EXPECT_FALSE(final_status.active());
  EXPECT_EQ(final_status.ended_by(), "stopped");
  EXPECT_GE(final_status.frames_written(), 5u);
  auto reader = recording::RecordingReader::open((rec_dir_ / "long.h5").string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  EXPECT_TRUE((*reader)->complete());
  EXPECT_EQ((*reader)->frames(), final_status.frames_written());
  EXPECT_EQ((*reader)->frames_lost(), final_status.frames_lost()) << "every loss counted is in the file";
  EXPECT_EQ((*reader)->info().compression.name(), "deflate:1");

  // polarctl record --on-daemon, end to end.
  auto cli = test::run_command({test::binary("client/polarctl"), "record", "--on-daemon", "cli.h5", "--frames", "8",
                                "--endpoint", endpoints_.control},
                               60s);
  EXPECT_EQ(cli.exit_code, 0) << cli.out;
  EXPECT_NE(cli.out.find("polard recorded " + (rec_dir_ / "cli.h5").string() + ": 8 frames written, "),
            std::string::npos)
      << cli.out;
  // Ctrl-C stops the recording polarctl started, and prints the final figures.
  {
    test::ChildProcess interrupted({test::binary("client/polarctl"), "record", "--on-daemon", "sigint.h5", "--endpoint",
                                    endpoints_.control});
    ASSERT_TRUE(interrupted.wait_for_output("polard records to", 20s)) << interrupted.output();
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (status().recording().frames_written() < 3 && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(100ms);
    EXPECT_EQ(interrupted.stop(SIGINT, 20s), std::optional<int>(0)) << interrupted.output();
    EXPECT_NE(interrupted.output().find("(ended: stopped)"), std::string::npos) << interrupted.output();
    EXPECT_FALSE(status().recording().active());
  }
  auto usage = test::run_command({test::binary("client/polarctl"), "record", "--on-daemon", "--endpoint",
                                  endpoints_.control},
                                 20s);
  EXPECT_EQ(usage.exit_code, 2) << usage.out;
  auto none = test::run_command({test::binary("client/polarctl"), "record", "--on-daemon", "--stop", "--endpoint",
                                 endpoints_.control},
                                20s);
  EXPECT_EQ(none.exit_code, 1) << none.out;
  EXPECT_NE(none.out.find("no recording is running"), std::string::npos) << none.out;

  // Without [record] directory (a reload applies [record] at once) nothing is written.
  write(false);
  v1::Request reload;
  reload.set_request_id(4);
  reload.mutable_reload_config();
  const auto reloaded = ask(reload);
  ASSERT_TRUE(reloaded.has_reload_config()) << reloaded.error().message();
  for (const auto &w : reloaded.reload_config().warnings())
    EXPECT_EQ(w.find("[record]"), std::string::npos) << "[record] applies without a restart: " << w;
  expect_error(start_recording("nodir.h5", 1), v1::ERROR_CODE_UNAVAILABLE, "record.directory",
               "[record] directory is not set");
  EXPECT_FALSE(fs::exists(rec_dir_ / "nodir.h5"));
}

// polard stopping (SIGTERM) ends the recording cleanly: the queued frames are written and the
// file is closed complete. Killed (SIGKILL), it leaves every frame flushed before the kill
// readable (the writer's crash safety: recording/recording_file.h).
TEST_F(DaemonRecordingTest, StoppingOrKillingPolardLeavesAReadableRecording) {
  ASSERT_NO_FATAL_FAILURE(start());
  auto wait_frames = [&](std::uint64_t n) {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (status().recording().frames_written() < n && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(100ms);
    return status().recording().frames_written();
  };
  ASSERT_TRUE(start_recording("term.h5", 0).has_start_recording());
  ASSERT_GE(wait_frames(5), 5u);
  EXPECT_EQ(daemon_->stop(SIGTERM, 15s), std::optional<int>(0)) << daemon_->output();
  EXPECT_NE(daemon_->output().find("term.h5: "), std::string::npos) << daemon_->output();
  auto reader = recording::RecordingReader::open((rec_dir_ / "term.h5").string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  EXPECT_TRUE((*reader)->complete()) << "closed by the shutdown";
  EXPECT_GE((*reader)->frames(), 5u);

  std::string error;
  daemon_ = test::start_polard(config_.string(), endpoints_, error);
  ASSERT_TRUE(daemon_) << error;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (status().frames_received() < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(start_recording("kill.h5", 0).has_start_recording());
  const std::uint64_t before_kill = wait_frames(5);
  ASSERT_GE(before_kill, 5u);
  daemon_->stop(SIGKILL, 5s);
  auto killed = recording::RecordingReader::open((rec_dir_ / "kill.h5").string());
  ASSERT_TRUE(killed.ok()) << killed.message();
  EXPECT_FALSE((*killed)->complete());
  EXPECT_GE((*killed)->frames(), before_kill) << "a frame status counted as written is in the file";
  std::vector<std::uint16_t> codes;
  for (std::uint64_t i = 0; i < (*killed)->frames(); ++i)
    EXPECT_TRUE((*killed)->read_codes(i, codes).ok()) << "frame " << i;
}

// The camera's frames change size mid-recording (a client sets Width): the recording cannot
// take them, so it ends with an error naming the change; the frames before stay readable.
TEST_F(DaemonRecordingTest, AGeometryChangeEndsTheRecordingWithTheReason) {
  ASSERT_NO_FATAL_FAILURE(start());
  ASSERT_TRUE(start_recording("geometry.h5", 0).has_start_recording());
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (status().recording().frames_written() < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(100ms);
  v1::Request set;
  set.set_request_id(5);
  set.mutable_set_feature()->set_name("Width");
  set.mutable_set_feature()->mutable_value()->set_int_value(512);
  const auto reply = ask(set);
  ASSERT_TRUE(reply.has_set_feature()) << reply.error().message();
  const auto end = wait_for_end(20s);
  EXPECT_FALSE(end.active());
  EXPECT_EQ(end.ended_by(), "error");
  EXPECT_NE(end.error().find("the camera's frames changed to 512x768 Mono12p (the recording is 1024x768 Mono12p)"),
            std::string::npos)
      << end.error();
  auto reader = recording::RecordingReader::open((rec_dir_ / "geometry.h5").string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  EXPECT_FALSE((*reader)->complete()) << "an error leaves it marked incomplete";
  EXPECT_EQ((*reader)->frames(), end.frames_written());
  EXPECT_EQ((*reader)->info().width, 1024);
}

} // namespace
} // namespace polar
