// The control socket under hostile clients, against a real polard on polar-fake-camera
// (run under unshare -n: the fake camera serves 127.0.0.1:3956). Issue 22, items 2 and 5:
// snapshot clients that never read keep polard's memory within the documented bound and
// give it back when they go; 10,000 pipelined requests from one socket are all answered;
// a snapshot asked while the camera is restarting waits for it and succeeds.
//
// The figures (RSS baseline/peak/after, replies) are printed as "[figures] ...".
#include <chrono>
#include <csignal>
#include <cstdint>
#include <iostream>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>

#include "child_process.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "zmq_receive.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// polard's documented bound (proto/README.md §4): reply bytes for all clients 96 MiB plus
// 8 MiB for errors, plus the frames those replies keep alive; the issue asks for <= 200 MB.
constexpr double kBoundMB = 200;
// What may stay after the clients left: the reply bytes themselves are checked to return to
// ~0 below; RSS keeps what glibc does not hand back from the fragmented arenas of the
// ZeroMQ I/O and worker threads, measured +8.7..+27 MB over this machine's runs (a 20 MB
// bound failed 3 times in 6 runs, whatever the overload policy). The failure this guards
// against kept 2.44 GB.
constexpr double kReturnMB = 32;

// VmRSS of `pid` in MB (kB / 1000 / 1.024 would be MiB; the issue speaks of MB of kB*1000).
double rss_mb(pid_t pid) { return double(test::resident_kib(pid)) / 1000.0; }

std::string serialized(const v1::Request &r) { return r.SerializeAsString(); }

v1::Request status_request(std::uint64_t id) {
  v1::Request r;
  r.set_request_id(id);
  r.set_client("control_backpressure_test");
  r.mutable_status();
  return r;
}

v1::Request snapshot_request(std::uint64_t id, std::uint32_t timeout_ms) {
  v1::Request r;
  r.set_request_id(id);
  r.set_client("control_backpressure_test");
  r.mutable_snapshot()->set_timeout_ms(timeout_ms);
  return r;
}

void send_request(zmq::socket_t &s, const v1::Request &r) {
  s.send(zmq::message_t(), zmq::send_flags::sndmore);
  const std::string bytes = serialized(r);
  s.send(zmq::buffer(bytes), zmq::send_flags::none);
}

// The Reply of the next message (planes after it are read and dropped).
std::optional<v1::Reply> receive_reply(zmq::socket_t &s, std::chrono::milliseconds timeout) {
  auto parts = test::receive(s, timeout);
  if (!parts || parts->size() < 2)
    return std::nullopt;
  v1::Reply r;
  if (!r.ParseFromArray((*parts)[1].data(), int((*parts)[1].size())))
    return std::nullopt;
  return r;
}

zmq::socket_t dealer(zmq::context_t &ctx, const std::string &endpoint) {
  zmq::socket_t s(ctx, zmq::socket_type::dealer);
  s.set(zmq::sockopt::linger, 0);
  s.connect(endpoint);
  return s;
}

class ControlBackpressureTest : public test::LiveDaemonTest {
protected:
  ControlBackpressureTest() : LiveDaemonTest("polar-control-backpressure") {}

  // Camera `serial` at `extra` geometry, polard on it, streaming; returns the control endpoint.
  std::string start_all(const std::string &serial, const std::vector<std::string> &extra = {}) {
    start_camera(serial, extra);
    if (!camera_)
      return {};
    test::DaemonEndpoints endpoints;
    std::string error;
    daemon_ = test::start_polard(write_config(serial), endpoints, error);
    if (!daemon_) {
      ADD_FAILURE() << error;
      return {};
    }
    EXPECT_TRUE(daemon_->wait_for_output("streaming", 30s)) << daemon_->output();
    return endpoints.control;
  }

  std::optional<v1::StatusReply> status(zmq::socket_t &s, std::uint64_t id) {
    send_request(s, status_request(id));
    for (auto end = Clock::now() + 5s; Clock::now() < end;) {
      auto r = receive_reply(s, 5s);
      if (r && r->request_id() == id && r->has_status())
        return r->status();
    }
    return std::nullopt;
  }

  void drain_daemon_output() { daemon_->wait_for_output("\x01never", 1ms); }

  zmq::context_t ctx_;
};

TEST_F(ControlBackpressureTest, SixtySnapshotClientsThatNeverReadStayWithinTheBoundAndGiveMemoryBack) {
  const std::string control = start_all(test::unique_serial("BP", "R"), {"--width", "640", "--height", "512", "--fps", "30"});
  ASSERT_FALSE(control.empty());
  const pid_t pid = daemon_->pid();
  zmq::socket_t reader = dealer(ctx_, control);
  // Warm up: a daemon that has served snapshots to clients that read them, a little late:
  // each of 6 clients gets a frame of its own (asked after the previous one was served)
  // and reads after the last one, so the frame pool (pipeline max_in_flight + 2 frames kept
  // for reuse) is full and the allocator warm: the baseline is a daemon in service.
  {
    std::vector<zmq::socket_t> readers;
    for (int c = 0; c < 6; ++c)
      readers.push_back(dealer(ctx_, control));
    std::uint64_t sid = 1;
    for (int round = 0; round < 2; ++round) {
      for (auto &r : readers) {
        auto before = status(reader, ++sid);
        ASSERT_TRUE(before.has_value());
        send_request(r, snapshot_request(++sid, 5000));
        for (auto end = Clock::now() + 10s; Clock::now() < end;) {
          auto now = status(reader, ++sid);
          ASSERT_TRUE(now.has_value());
          if (now->control().snapshots() > before->control().snapshots())
            break;
          std::this_thread::sleep_for(5ms);
        }
      }
      for (auto &r : readers) {
        auto reply = receive_reply(r, 10s);
        ASSERT_TRUE(reply && reply->has_snapshot()) << (reply ? reply->DebugString() : "no reply");
      }
    }
  }
  std::this_thread::sleep_for(1s);
  const double baseline = rss_mb(pid);

  constexpr int kClients = 60, kRequests = 24;
  std::vector<zmq::socket_t> idle;
  for (int c = 0; c < kClients; ++c) {
    zmq::socket_t s(ctx_, zmq::socket_type::dealer);
    s.set(zmq::sockopt::linger, 0);
    // Never read, and let as little as possible be read on its behalf: one message in
    // this process, a small kernel buffer; the rest stays with polard.
    s.set(zmq::sockopt::rcvhwm, 1);
    s.set(zmq::sockopt::rcvbuf, 4096);
    s.connect(control);
    idle.push_back(std::move(s));
  }
  // In rounds, so that snapshot slots free up between them (at most 4 are pending at
  // once) and as many snapshots as the camera's frames allow are served to clients that
  // will not read them: what grew polard to 2.44 GB before replies were bounded.
  double peak = baseline;
  std::uint64_t held_peak = 0, id = 100000;
  auto sample = [&] {
    peak = std::max(peak, rss_mb(pid));
    if (auto s = status(reader, ++id))
      held_peak = std::max<std::uint64_t>(held_peak, s->control().reply_bytes_held());
    drain_daemon_output();
  };
  for (int k = 0; k < kRequests; ++k) {
    for (int c = 0; c < kClients; ++c) {
      send_request(idle[std::size_t(c)], snapshot_request(std::uint64_t(1000 + c * 100 + k), 2000));
      if (c % 4 == 3)
        std::this_thread::sleep_for(10ms);
    }
    sample();
  }
  for (const auto end = Clock::now() + 4s; Clock::now() < end;) {
    sample();
    std::this_thread::sleep_for(100ms);
  }
  auto during = status(reader, ++id);
  ASSERT_TRUE(during.has_value());
  const auto &c = during->control();
  EXPECT_LE(c.reply_bytes_held(), c.reply_bytes_limit() + (8u << 20)) << during->DebugString();
  EXPECT_GT(c.busy(), 0u) << "clients over the limits were told BUSY";
  EXPECT_GT(c.replies_refused() + c.requests_discarded(), 0u) << "the reply limits were reached: " << c.DebugString();
  EXPECT_LT(peak, baseline + kBoundMB);

  idle.clear(); // they disconnect
  double after = 0;
  for (int i = 0; i < 50; ++i) { // up to 5 s for ZeroMQ to close their connections
    std::this_thread::sleep_for(100ms);
    after = rss_mb(pid);
    if (after < baseline + kReturnMB / 2)
      break;
  }
  auto left = status(reader, ++id);
  ASSERT_TRUE(left.has_value());
  std::cout << "[figures] 60 non-reading snapshot clients x 24, 640x512: RSS baseline " << baseline << " MB, peak "
            << peak << " MB, after they left " << after << " MB; reply bytes held peak " << held_peak
            << ", now " << left->control().reply_bytes_held() << "; requests " << c.requests() << ", busy "
            << c.busy() << ", replies refused " << c.replies_refused() << ", requests discarded "
            << c.requests_discarded() << ", clients cut off " << c.clients_cut_off() << ", memory trims "
            << left->control().memory_trims() << std::endl;
  EXPECT_LT(after, baseline + kReturnMB);
  EXPECT_EQ(left->control().reply_bytes_held() < (1u << 20), true) << left->control().DebugString();
  // polard still serves.
  send_request(reader, snapshot_request(9999, 5000));
  auto r = receive_reply(reader, 10s);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->has_snapshot()) << r->DebugString();
}

TEST_F(ControlBackpressureTest, TenThousandPipelinedRequestsFromOneSocketAreEachAnswered) {
  const std::string control = start_all(test::unique_serial("BP", "P"));
  ASSERT_FALSE(control.empty());
  zmq::socket_t s = dealer(ctx_, control);
  constexpr std::uint64_t kRequests = 10000;
  for (std::uint64_t id = 1; id <= kRequests; ++id)
    send_request(s, status_request(id));
  std::set<std::uint64_t> answered;
  std::uint64_t errors = 0, duplicates = 0;
  while (answered.size() < kRequests) {
    auto r = receive_reply(s, 10s);
    if (!r)
      break;
    duplicates += !answered.insert(r->request_id()).second;
    errors += r->has_error();
  }
  auto st = status(s, kRequests + 1);
  ASSERT_TRUE(st.has_value());
  std::cout << "[figures] 10000 pipelined status requests: " << answered.size() << " answered (" << errors
            << " errors), " << kRequests - answered.size() << " lost, " << duplicates
            << " duplicates; reply bytes held at most " << st->control().peak_reply_bytes_held() << ", discarded "
            << st->control().requests_discarded() << "; one status reply " << st->ByteSizeLong() << " bytes" << std::endl;
  EXPECT_EQ(st->control().requests_discarded(), 0u);
  EXPECT_EQ(answered.size(), kRequests) << "lost: " << kRequests - answered.size();
  EXPECT_EQ(duplicates, 0u);
  EXPECT_EQ(*answered.begin(), 1u);
  EXPECT_EQ(*answered.rbegin(), kRequests);
}

TEST_F(ControlBackpressureTest, ASnapshotAskedWhileTheCameraRestartsWaitsForItAndSucceeds) {
  const std::string serial = test::unique_serial("BP", "S");
  const std::string control = start_all(serial);
  ASSERT_FALSE(control.empty());
  zmq::socket_t s = dealer(ctx_, control);

  camera_->stop(SIGKILL, 10s);
  camera_.reset();
  const auto killed = Clock::now();
  // The daemon sees the loss after lost_after_s = 1 (later by up to one GVCP read's retries,
  // 2.5 s, if the camera died during a register read) and starts reopening: the snapshot is
  // asked then (polard answered UNAVAILABLE at once before snapshots waited).
  std::string state;
  for (std::uint64_t id = 1; Clock::now() - killed < 5s; ++id) {
    auto st = status(s, id);
    ASSERT_TRUE(st.has_value());
    state = v1::CameraState_Name(st->state());
    if (st->state() != v1::CAMERA_STATE_STREAMING)
      break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_NE(state, "CAMERA_STATE_STREAMING") << "polard did not see the camera go:\n" << daemon_->output();
  send_request(s, snapshot_request(500, 15000));
  const auto asked = Clock::now();
  ASSERT_NO_FATAL_FAILURE(start_camera(serial)); // back within 2 s of the kill
  const double back_after = std::chrono::duration<double>(Clock::now() - killed).count();
  std::optional<v1::Reply> r;
  while ((r = receive_reply(s, 20s)) && r->request_id() != 500) {
  }
  ASSERT_TRUE(r.has_value()) << "no reply to the snapshot";
  const double waited = std::chrono::duration<double>(Clock::now() - asked).count();
  std::cout << "[figures] snapshot asked in state " << state << ", camera back " << back_after
            << " s after the kill, answered after " << waited << " s: "
            << (r->has_snapshot() ? "snapshot" : r->error().message()) << std::endl;
  if (back_after > 2.5) // the fake camera took long to start (a loaded machine): the snapshot waited longer
    std::cout << "note: the camera was back only " << back_after << " s after the kill" << std::endl;
  ASSERT_TRUE(r->has_snapshot()) << r->DebugString();
  EXPECT_EQ(r->snapshot().header().camera_serial(), serial);
  auto st = status(s, 600);
  ASSERT_TRUE(st.has_value());
  EXPECT_GE(st->control().snapshots_waited(), 1u);

  // A camera that does not come back: UNAVAILABLE naming the state and the timeout, at the deadline.
  camera_->stop(SIGKILL, 10s);
  camera_.reset();
  std::this_thread::sleep_for(1500ms);
  send_request(s, snapshot_request(700, 1500));
  const auto t0 = Clock::now();
  while ((r = receive_reply(s, 10s)) && r->request_id() != 700) {
  }
  ASSERT_TRUE(r.has_value());
  EXPECT_GE(Clock::now() - t0, 1400ms) << "answered at the deadline, not at once";
  ASSERT_TRUE(r->has_error()) << r->DebugString();
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_UNAVAILABLE);
  EXPECT_NE(r->error().message().find("no frame within 1500 ms (snapshot.timeout_ms): the camera is "),
            std::string::npos)
      << r->error().message();
}

} // namespace
} // namespace polar
