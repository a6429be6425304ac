// Issue 17, triggers: polar-fake-camera and polard with [camera] trigger = software. Exactly
// one frame per TriggerRequest, answered with that frame's id; no frame without one; a camera
// idle in trigger mode is waiting, never lost, while a camera that is gone still is; the
// refusals name what is wrong (free-running daemon, a time too far ahead or past, a second
// trigger while one waits).
#include <chrono>
#include <csignal>
#include <filesystem>
#include <gtest/gtest.h>
#include <iostream>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "child_process.h"
#include "control_request.h"
#include "core/clock.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "received_frame.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

class TriggerTest : public test::LiveDaemonTest {
protected:
  TriggerTest() : LiveDaemonTest("polard-trigger") {}


  void start(const std::string &serial, const std::string &camera_keys, const std::vector<std::string> &camera_args = {}) {
    std::vector<std::string> args = {"--width", "320", "--height", "256", "--fps", "20"};
    args.insert(args.end(), camera_args.begin(), camera_args.end());
    start_camera(serial, args);
    std::string error;
    daemon_ = test::start_polard(write_config(serial, "", "intensity,raw", camera_keys), endpoints_, error);
    ASSERT_TRUE(daemon_) << error;
    for (auto deadline = Clock::now() + 20s; Clock::now() < deadline; std::this_thread::sleep_for(100ms))
      if (status().state() == v1::CAMERA_STATE_STREAMING)
        return;
    FAIL() << "the camera never streamed\n" << daemon_->output();
  }

  v1::StatusReply status() { return test::ask_status(context_, endpoints_.control); }

  v1::Reply trigger(std::uint64_t id, std::uint64_t at_host_ns = 0, std::uint32_t timeout_ms = 5000) {
    v1::Request request;
    request.set_request_id(id);
    auto *t = request.mutable_trigger();
    t->set_trigger_id(id);
    t->set_at_host_ns(at_host_ns);
    t->set_timeout_ms(timeout_ms);
    t->set_header_only(true); // ask_control reads the last part: the Reply, with no planes after it
    return test::ask_control(context_, endpoints_.control, request, 15s);
  }

  zmq::context_t context_{1};
  test::DaemonEndpoints endpoints_;
};

TEST_F(TriggerTest, EachSoftwareTriggerGetsExactlyOneFrameAndItsId) {
  const std::string serial = test::unique_serial("PK", "T");
  ASSERT_NO_FATAL_FAILURE(start(serial, "trigger = software\n"));
  zmq::socket_t sub(context_, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 1500);
  sub.set(zmq::sockopt::subscribe, serial + "/polar");
  sub.connect(endpoints_.publish);

  // Streaming, and waiting: the camera sends nothing until triggered.
  std::this_thread::sleep_for(1500ms);
  auto st = status();
  EXPECT_EQ(st.trigger().mode(), "software");
  EXPECT_EQ(st.trigger().source(), "Software");
  EXPECT_TRUE(st.trigger().waiting());
  EXPECT_EQ(st.frames_received(), 0u) << "a frame came without a trigger";
  EXPECT_EQ(st.trigger().seconds_since_frame(), -1.0);
  EXPECT_FALSE(test::receive_frame(sub)) << "a frame was published without a trigger";

  std::vector<std::uint64_t> ids;
  for (std::uint64_t n = 1; n <= 5; ++n) {
    const std::uint64_t before = realtime_ns();
    const v1::Reply reply = trigger(100 + n);
    ASSERT_TRUE(reply.has_snapshot()) << reply.error().message() << "\n" << daemon_->output();
    const v1::FrameHeader &h = reply.snapshot().header();
    EXPECT_EQ(h.planes_size(), 0) << "header_only";
    EXPECT_EQ(h.trigger().trigger_id(), 100 + n);
    EXPECT_EQ(h.trigger().scheduled_ns(), 0u);
    EXPECT_GE(h.trigger().issued_ns(), before);
    EXPECT_GE(h.trigger().acknowledged_ns(), h.trigger().issued_ns());
    EXPECT_GE(h.host_timestamp_ns(), h.trigger().issued_ns()) << "a frame from before the trigger";
    ids.push_back(h.frame_id());
    // The same frame went to the subscribers, and only it.
    auto published = test::receive_frame(sub);
    ASSERT_TRUE(published) << "trigger " << n << ": nothing published";
    EXPECT_EQ(published->header.frame_id(), h.frame_id());
  }
  for (std::size_t i = 1; i < ids.size(); ++i)
    EXPECT_EQ(ids[i], ids[i - 1] + 1) << "one frame per trigger";
  EXPECT_FALSE(test::receive_frame(sub)) << "a frame without a trigger after the last one";
  st = status();
  EXPECT_EQ(st.frames_received(), 5u);
  EXPECT_EQ(st.trigger().triggers_sent(), 5u);
  EXPECT_EQ(st.trigger().triggers_answered(), 5u);
  EXPECT_EQ(st.trigger().triggers_missed(), 0u);
  EXPECT_GE(st.trigger().seconds_since_frame(), 1.0);

  // Scheduled: fired at the time asked, and a second trigger meanwhile is BUSY.
  const std::uint64_t at = realtime_ns() + 800'000'000ull;
  std::thread first([&] {
    const v1::Reply reply = trigger(200, at);
    ASSERT_TRUE(reply.has_snapshot()) << reply.error().message();
    const auto &t = reply.snapshot().header().trigger();
    EXPECT_EQ(t.scheduled_ns(), at);
    EXPECT_GE(t.issued_ns(), at) << "fired early";
    // Generous: the trigger thread is woken by the kernel on a loaded 2-core machine.
    EXPECT_LE(t.issued_ns() - at, 50'000'000u) << "fired more than 50 ms late";
    std::cout << "scheduled trigger sent " << double(t.issued_ns() - at) / 1e6 << " ms after its time, acknowledged "
              << double(t.acknowledged_ns() - t.issued_ns()) / 1e6 << " ms later\n";
  });
  std::this_thread::sleep_for(200ms);
  const v1::Reply busy = trigger(201);
  EXPECT_EQ(busy.error().code(), v1::ERROR_CODE_BUSY) << busy.error().message();
  EXPECT_NE(busy.error().message().find("trigger 200"), std::string::npos) << busy.error().message();
  first.join();

  // When: at most 10 s ahead, at most 1 s past.
  for (const auto &[when, words] : {std::pair(realtime_ns() + 20'000'000'000ull, "ahead"),
                                    std::pair(realtime_ns() - 5'000'000'000ull, "in the past")}) {
    const v1::Reply refused = trigger(300, when);
    EXPECT_EQ(refused.error().code(), v1::ERROR_CODE_INVALID_VALUE);
    EXPECT_EQ(refused.error().field(), "trigger.at_host_ns");
    EXPECT_NE(refused.error().message().find(words), std::string::npos) << refused.error().message();
  }
  EXPECT_EQ(status().trigger().triggers_sent(), 6u) << "a refused trigger fired";
}

TEST_F(TriggerTest, ACameraIdleInTriggerModeIsWaitingNotLostButAGoneOneIsStillLost) {
  const std::string serial = test::unique_serial("PK", "W");
  // lost_after_s = 1 (write_config): a free-running camera silent this long would be lost.
  ASSERT_NO_FATAL_FAILURE(start(serial, "trigger = software\n"));
  const auto since = status().state_since_ns();
  for (int i = 0; i < 6; ++i) {
    std::this_thread::sleep_for(1s);
    const auto st = status();
    ASSERT_EQ(st.state(), v1::CAMERA_STATE_STREAMING) << st.last_error();
    // state_since_ns is now minus the time in the state: equal to a few µs while it holds.
    EXPECT_NEAR(double(st.state_since_ns()), double(since), 10e6) << "the state changed while idle";
    EXPECT_TRUE(st.trigger().waiting());
  }
  EXPECT_EQ(status().reconnects(), 0u);
  EXPECT_EQ(status().last_error(), "");

  // The GigE heartbeat still sees a camera that is gone.
  camera_->stop(SIGKILL, 5s);
  v1::StatusReply st;
  // (last_error comes with the camera worker's next status, shortly after the state.)
  for (auto deadline = Clock::now() + 20s; Clock::now() < deadline; std::this_thread::sleep_for(200ms))
    if ((st = status()).state() != v1::CAMERA_STATE_STREAMING && !st.last_error().empty())
      break;
  EXPECT_NE(st.state(), v1::CAMERA_STATE_STREAMING) << "a killed camera still counts as streaming";
  EXPECT_NE(st.last_error().find("heartbeat"), std::string::npos) << st.last_error();
  EXPECT_FALSE(st.trigger().waiting());
  const v1::Reply refused = trigger(1);
  EXPECT_EQ(refused.error().code(), v1::ERROR_CODE_UNAVAILABLE) << refused.error().message();
}

// The fake camera's Line1 is driven by signals (SIGUSR1 a rising edge, SIGUSR2 a falling one);
// its device clock is CLOCK_REALTIME, and a triggered frame is stamped at its exposure start.
TEST_F(TriggerTest, AHardwareTriggerStartsOneFrameAfterTheConfiguredDelayOnTheConfiguredEdge) {
  const std::string serial = test::unique_serial("PK", "H");
  ASSERT_NO_FATAL_FAILURE(start(serial,
                                "trigger = hardware\ntrigger_source = Line1\ntrigger_activation = RisingEdge\n"
                                "trigger_delay_us = 50000\nexposure_us = 1000\n",
                                {"--trigger-line", "Line1"}));
  zmq::socket_t sub(context_, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 1500);
  sub.set(zmq::sockopt::subscribe, serial + "/polar");
  sub.connect(endpoints_.publish);
  std::this_thread::sleep_for(500ms); // the subscription reaches polard
  auto st = status();
  EXPECT_EQ(st.trigger().mode(), "hardware");
  EXPECT_EQ(st.trigger().source(), "Line1");
  EXPECT_TRUE(st.trigger().waiting());

  std::vector<std::uint64_t> ids;
  for (int n = 0; n < 3; ++n) {
    const std::uint64_t t0 = realtime_ns();
    ASSERT_EQ(::kill(camera_->pid(), SIGUSR1), 0);
    auto frame = test::receive_frame(sub);
    ASSERT_TRUE(frame) << "edge " << n << ": no frame\n" << camera_->output();
    const double delay_ms = (double(frame->header.timestamp_ns()) - double(t0)) / 1e6;
    // 50 ms configured; the signal reaches the camera's thread within a few ms here (slack for
    // a loaded machine: 15 ms).
    EXPECT_GE(delay_ms, 50.0) << "exposure started before the delay";
    EXPECT_LE(delay_ms, 65.0);
    ids.push_back(frame->header.frame_id());
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(ids[1], ids[0] + 1);
  EXPECT_EQ(ids[2], ids[1] + 1);
  // A falling edge does not start a frame on a RisingEdge trigger; nor does a software trigger.
  ASSERT_EQ(::kill(camera_->pid(), SIGUSR2), 0);
  EXPECT_FALSE(test::receive_frame(sub)) << "a falling edge started a frame";
  const v1::Reply refused = trigger(5);
  EXPECT_EQ(refused.error().code(), v1::ERROR_CODE_FAILED_PRECONDITION);
  EXPECT_NE(refused.error().message().find("Line1 (RisingEdge)"), std::string::npos) << refused.error().message();
  st = status();
  EXPECT_EQ(st.frames_received(), 3u);
  EXPECT_EQ(st.state(), v1::CAMERA_STATE_STREAMING);
}

// An edge the camera does not offer: the camera is not opened (it would free-run or trigger on
// something else), and the error names the key and the camera's entries.
TEST_F(TriggerTest, AnEdgeTheCameraLacksIsAnOpenErrorNamingTheKeyAndTheEntries) {
  const std::string serial = test::unique_serial("PK", "E");
  start_camera(serial, {"--width", "320", "--height", "256"});
  std::string error;
  daemon_ = test::start_polard(
      write_config(serial, "", "intensity,raw", "trigger = hardware\ntrigger_activation = AnyEdge\n"), endpoints_, error);
  ASSERT_TRUE(daemon_) << error;
  v1::StatusReply st;
  for (auto deadline = Clock::now() + 20s; Clock::now() < deadline; std::this_thread::sleep_for(200ms))
    if (!(st = status()).last_error().empty())
      break;
  EXPECT_NE(st.state(), v1::CAMERA_STATE_STREAMING);
  EXPECT_NE(st.last_error().find("[camera] trigger_activation = AnyEdge: the camera's TriggerActivation has no entry "
                                 "AnyEdge; it offers: RisingEdge, FallingEdge"),
            std::string::npos)
      << st.last_error();
}

TEST_F(TriggerTest, AFreeRunningDaemonRefusesATriggerNamingTheKey) {
  const std::string serial = test::unique_serial("PK", "F");
  ASSERT_NO_FATAL_FAILURE(start(serial, ""));
  const v1::Reply refused = trigger(7);
  EXPECT_EQ(refused.error().code(), v1::ERROR_CODE_FAILED_PRECONDITION);
  EXPECT_EQ(refused.error().field(), "trigger");
  EXPECT_NE(refused.error().message().find("[camera] trigger is free"), std::string::npos)
      << refused.error().message();
  EXPECT_EQ(status().trigger().mode(), "free");
  EXPECT_FALSE(status().trigger().waiting());
}

} // namespace
} // namespace polar
