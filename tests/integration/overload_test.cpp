// [demosaic] overload with real processes: polar-fake-camera serving pre-rendered frames
// faster than polard's PFADN pool (1 thread) demosaics them. latest (the default) publishes
// the newest frame, skips and counts the older ones, keeps camera order and keeps latency near
// one processing time; queue processes every queued frame and its latency grows to several.
// Latency is judged against the processing time polard itself reports (status.processing),
// with margins, never against wall-clock figures of this machine.
#include <array>
#include <chrono>
#include <fstream>
#include <string>
#include <vector>
#include <gtest/gtest.h>
#include <optional>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "child_process.h"
#include "control_request.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "../fake-camera/frame_index.h"

namespace polar {
namespace {

using namespace std::chrono_literals;

constexpr double kCameraFps = 20.0;
constexpr double kPeriodNs = 1e9 / kCameraFps;

class OverloadTest : public test::LiveDaemonTest {
protected:
  OverloadTest() : LiveDaemonTest("polard-overload") {}

  // The fake camera at 20 fps, 1600x1024 Mono12p, 4 frames pre-rendered (so that rendering
  // does not take the cores from polard), and polard on PFADN with one worker: about
  // 0.28 s a frame here (the kernels of issue 20's session), several camera periods.
  void start(const std::string &overload_line) {
    serial_ = test::unique_serial("PO", "L");
    start_camera(serial_, {"--fps", "20", "--width", "1600", "--height", "1024", "--prerender", "4"});
    ASSERT_FALSE(HasFatalFailure());
    const auto path = dir_ / (serial_ + ".conf");
    std::ofstream(path) << "[camera]\nserial = " << serial_
                        << "\n[demosaic]\nmethod = pfadn\nthreads = 1\n" << overload_line
                        << "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = intensity\n"
                           "[control]\nendpoint = tcp://127.0.0.1:*\n";
    std::string error;
    daemon_ = test::start_polard(path.string(), endpoints_, error);
    ASSERT_TRUE(daemon_) << error;
  }

  v1::StatusReply status() { return test::ask_status(context_, endpoints_.control); }


  // Receives `frames` messages after `warm_up` more; returns their camera frame indices in
  // arrival order (the ids unwrapped) and the last header.
  std::vector<std::uint64_t> receive(int warm_up, int frames, v1::FrameHeader &last) {
    zmq::socket_t sub(context_, zmq::socket_type::sub);
    sub.set(zmq::sockopt::rcvtimeo, 30000);
    sub.set(zmq::sockopt::subscribe, serial_ + "/polar");
    sub.connect(endpoints_.publish);
    fake_camera::FrameIndexUnwrapper unwrap;
    std::vector<std::uint64_t> indices;
    for (int n = 0; n < warm_up + frames; ++n) {
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(sub, std::back_inserter(parts)) || parts.size() < 2) {
        ADD_FAILURE() << "no frame; polard said:\n" << daemon_->output();
        break;
      }
      v1::FrameHeader h;
      EXPECT_TRUE(h.ParseFromArray(parts[1].data(), int(parts[1].size())));
      const auto index = unwrap.index_for(h.frame_id());
      EXPECT_TRUE(index.has_value()) << h.frame_id();
      if (n >= warm_up && index)
        indices.push_back(*index);
      last = h;
    }
    return indices;
  }

  std::string serial_;
  test::DaemonEndpoints endpoints_;
  zmq::context_t context_{1};
};

// Strictly increasing: never out of order, never a frame twice.
void expect_camera_order(const std::vector<std::uint64_t> &indices) {
  for (std::size_t i = 1; i < indices.size(); ++i)
    EXPECT_LT(indices[i - 1], indices[i]) << "published out of order at message " << i;
}

double ms(std::uint64_t ns) { return double(ns) / 1e6; }

TEST_F(OverloadTest, LatestFrameWinsSkipsCountsAndKeepsLatencyNearOneProcessingTime) {
  ASSERT_NO_FATAL_FAILURE(start("")); // the default
  v1::FrameHeader last;
  const auto indices = receive(4, 16, last);
  ASSERT_FALSE(HasFailure());
  expect_camera_order(indices);

  const auto s = status();
  EXPECT_EQ(s.overload(), "latest");
  ASSERT_GT(s.processing().samples(), 10u);
  const double processing_p50 = double(s.processing().p50_ns());
  ASSERT_GT(processing_p50, 2 * kPeriodNs) << "the pool was not slower than the camera: the test shows nothing";
  ASSERT_GT(s.frames_received(), 2 * s.frames_published()) << "the camera was not faster than the pool";
  EXPECT_EQ(s.drops().queue_full(), 0u) << "under latest, what a full queue passes over counts as skipped";

  // Frames were skipped, and the published frames jump over them.
  EXPECT_GT(s.drops().skipped_frames(), 0u);
  EXPECT_GT(last.drops().skipped_frames(), 0u) << "the frame header counts them too";
  std::uint64_t jumped = 0;
  for (std::size_t i = 1; i < indices.size(); ++i)
    jumped += indices[i] - indices[i - 1] - 1;
  EXPECT_GT(jumped, 0u);
  // Every camera frame polard received is published, skipped, dropped, in flight or queued:
  // skips account for nearly all the frames not published (status is read after the stream,
  // so a few more frames may have come meanwhile).
  const std::uint64_t not_published = s.frames_received() - s.frames_published();
  const std::uint64_t accounted = s.drops().skipped_frames() + s.queue_capacity() + 2;
  EXPECT_LE(not_published, accounted + 4) << "frames lost without a count";
  EXPECT_GE(not_published + 2, s.drops().skipped_frames()) << "more skips counted than frames not published";

  // A frame waits at most about one camera period in the queue (it was the newest) and no
  // other frame's processing: latency ~ processing + period (+ decode and publish).
  EXPECT_LT(double(s.latency().p50_ns()), 1.5 * processing_p50 + 2 * kPeriodNs + 100e6)
      << "latency p50 " << ms(s.latency().p50_ns()) << " ms, processing p50 " << ms(s.processing().p50_ns())
      << " ms; " << s.frames_received() << " frames received, " << s.frames_published() << " published";
  EXPECT_LT(double(s.latency().p99_ns()), 1.5 * double(s.processing().max_ns()) + 2 * kPeriodNs + 200e6)
      << "latency p99 " << ms(s.latency().p99_ns()) << " ms, processing max " << ms(s.processing().max_ns())
      << " ms";

  // polarctl status shows the policy and the count, as text and as JSON.
  auto text = test::run_command({test::binary("client/polarctl"), "status", "--endpoint", endpoints_.control}, 30s);
  EXPECT_EQ(text.exit_code, 0) << text.out;
  EXPECT_NE(text.out.find("for a newer frame (overload latest)"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("processing  p50 "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find(", fp32\n"), std::string::npos) << text.out;
  auto json =
      test::run_command({test::binary("client/polarctl"), "status", "--endpoint", endpoints_.control, "--json"}, 30s);
  EXPECT_EQ(json.exit_code, 0) << json.out;
  EXPECT_NE(json.out.find("\"skipped_frames\""), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"overload\": \"latest\""), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"precision\": \"fp32\""), std::string::npos) << json.out;
  EXPECT_EQ(last.demosaic().precision(), "fp32");
}

TEST_F(OverloadTest, QueueProcessesQueuedFramesInTurnAndLatencyGrows) {
  ASSERT_NO_FATAL_FAILURE(start("overload = queue\n"));
  v1::FrameHeader last;
  const auto indices = receive(4, 16, last);
  ASSERT_FALSE(HasFailure());
  expect_camera_order(indices);

  const auto s = status();
  EXPECT_EQ(s.overload(), "queue");
  const double processing_p50 = double(s.processing().p50_ns());
  ASSERT_GT(processing_p50, 2 * kPeriodNs) << "the pool was not slower than the camera: the test shows nothing";
  ASSERT_GT(s.frames_received(), 2 * s.frames_published()) << "the camera was not faster than the pool";
  EXPECT_EQ(s.drops().skipped_frames(), 0u);
  EXPECT_GT(s.drops().queue_full(), 0u) << "the camera queue overflows instead";
  // Each frame waits in the full queue (drop oldest keeps the newest 4: about 4 camera periods)
  // and behind the frame in the pool (one processing time), then is processed: ~2 processing
  // times + 3.5 periods, where latest-frame-wins gives ~1 processing time + half a period.
  EXPECT_GT(double(s.latency().p50_ns()), 1.5 * processing_p50 + 2 * kPeriodNs)
      << "latency p50 " << ms(s.latency().p50_ns()) << " ms, processing p50 " << ms(s.processing().p50_ns())
      << " ms; " << s.frames_received() << " frames received, " << s.frames_published() << " published";
}

} // namespace
} // namespace polar
