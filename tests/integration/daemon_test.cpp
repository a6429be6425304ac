// polard as it runs in the field, with real processes: polar-fake-camera on loopback,
// polard talking to it through Aravis, and ZeroMQ subscribers/control clients here.
#include <chrono>
#include <csignal>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <gtest/gtest.h>
#include <optional>
#include <thread>
#include <unistd.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "child_process.h"
#include "control_request.h"
#include "received_frame.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "core/quality_metrics.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "scene/render.h"
#include "scene/scene.h"
#include "../fake-camera/frame_index.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;

std::string unique_serial(const std::string &tag) { return test::unique_serial("PT", tag); }

using Endpoints = test::DaemonEndpoints;

class DaemonTest : public test::LiveDaemonTest {
protected:
  DaemonTest() : LiveDaemonTest("polard-test") {}

  Endpoints start_daemon(const std::string &config) {
    Endpoints endpoints;
    std::string error;
    daemon_ = test::start_polard(config, endpoints, error);
    EXPECT_TRUE(daemon_) << error;
    return endpoints;
  }

  // A SUB socket on <serial>/polar that waits up to 15 s for each message.
  zmq::socket_t subscribe(const std::string &endpoint, const std::string &serial) {
    zmq::socket_t sub(context_, zmq::socket_type::sub);
    sub.set(zmq::sockopt::rcvtimeo, 15000);
    sub.set(zmq::sockopt::subscribe, serial + "/polar");
    sub.connect(endpoint);
    return sub;
  }

  v1::Reply control(const std::string &endpoint, const v1::Request &request) {
    return test::ask_control(context_, endpoint, request);
  }

  v1::StatusReply status(const std::string &endpoint) { return test::ask_status(context_, endpoint); }

  // After the camera was killed: whether status says it is lost (or reopening) within 10 s.
  bool wait_until_lost(const std::string &endpoint) {
    for (int i = 0; i < 100; ++i) {
      std::this_thread::sleep_for(100ms);
      const auto st = status(endpoint).state();
      if (st == v1::CAMERA_STATE_LOST || st == v1::CAMERA_STATE_REOPENING)
        return true;
    }
    return false;
  }

  zmq::context_t context_{1};
};

using Received = test::ReceivedFrame;

ImageF plane(const Received &r, int index) {
  const auto &d = r.header.planes(index);
  ImageF out(int(d.width()), int(d.height()));
  const auto &part = r.parts[std::size_t(2 + index)];
  if (d.dtype() == v1::PLANE_DTYPE_F32 && part.size() == out.bytes())
    std::memcpy(out.data(), part.data(), part.size());
  return out;
}

// The frame id tells which scene frame the fake camera rendered: recompute the truth
// and hold the published planes to bilinear's accuracy on this scene (~33 dB / ~4°,
// tests/unit/demosaic_accuracy_test.cpp); a wrong phase, frame index, plane order or a
// frame with missing packets is far outside these bounds.
void expect_accurate_frame(const Received &r, const scene::Scene &scene) {
  const auto &h = r.header;
  const auto index = fake_camera::first_index_for_frame_id(h.frame_id());
  ASSERT_TRUE(index.has_value());
  scene::Truth truth;
  const scene::SensorRegion region{int(h.roi().offset_x()), int(h.roi().offset_y()), int(h.roi().width()),
                                   int(h.roi().height())};
  ASSERT_TRUE(scene::render_truth(scene, *index, region, truth).ok());
  QualityOptions o;
  o.border = 6;
  auto q = measure_quality(plane(r, 0), plane(r, 1), plane(r, 2), truth.s0, truth.aolp, truth.dolp, o);
  ASSERT_TRUE(q.ok()) << q.message();
  EXPECT_GT(q->s0_psnr_db, 28.0) << "frame id " << h.frame_id();
  EXPECT_LT(q->aolp_mae_deg_masked, 8.0) << "frame id " << h.frame_id();
}

// Receives `frames` messages from `sub`, numbered one after the other, each with planes
// accurate for the fake camera's scene; `check` sees each one too. `daemon` is polard, whose
// output explains a missing frame.
void expect_accurate_stream(zmq::socket_t &sub, int frames, const test::ChildProcess &daemon,
                            const std::function<void(const Received &)> &check = nullptr) {
  auto scene = scene::make_scene({.name = "spheres", .seed = 0});
  ASSERT_TRUE(scene.ok()) << scene.message();
  std::uint64_t last_sequence = 0;
  for (int n = 0; n < frames; ++n) {
    auto r = test::receive_frame(sub);
    ASSERT_TRUE(r.has_value()) << "no frame; polard said:\n" << daemon.output();
    if (last_sequence) {
      EXPECT_EQ(r->header.sequence(), last_sequence + 1) << "gap in published sequence numbers";
    }
    last_sequence = r->header.sequence();
    if (check)
      check(*r);
    if (::testing::Test::HasFatalFailure())
      return;
    expect_accurate_frame(*r, **scene);
  }
}

TEST_F(DaemonTest, PublishesCorrectFramesAndAnswersStatus) {
  const std::string serial = unique_serial("A");
  start_camera(serial);
  const Endpoints ep = start_daemon(write_config(serial));
  ASSERT_FALSE(ep.publish.empty());

  zmq::socket_t sub = subscribe(ep.publish, serial);

  expect_accurate_stream(sub, 6, *daemon_, [&](const Received &r) {
    const auto &h = r.header;
    EXPECT_EQ(std::string(static_cast<const char *>(r.parts[0].data()), r.parts[0].size()), serial + "/polar");
    EXPECT_EQ(h.camera_serial(), serial);
    EXPECT_EQ(h.pixel_format(), "Mono12p");
    EXPECT_EQ(h.roi().width(), 320u);
    EXPECT_EQ(h.demosaic().method(), "bilinear");
    EXPECT_GT(h.host_timestamp_ns(), 0u);
    ASSERT_EQ(h.planes_size(), 4);
    ASSERT_EQ(r.parts.size(), 6u);
    EXPECT_EQ(h.planes(0).kind(), v1::PLANE_KIND_INTENSITY);
    EXPECT_EQ(h.planes(1).kind(), v1::PLANE_KIND_AOLP);
    EXPECT_EQ(h.planes(2).kind(), v1::PLANE_KIND_DOLP);
    EXPECT_EQ(h.planes(3).kind(), v1::PLANE_KIND_RAW);
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(r.parts[std::size_t(2 + i)].size(), std::size_t(320 * 256 * 4));
  });
  ASSERT_FALSE(HasFatalFailure());

  const auto s = status(ep.control);
  EXPECT_EQ(s.state(), v1::CAMERA_STATE_STREAMING);
  EXPECT_EQ(s.camera().serial(), serial);
  EXPECT_GT(s.frames_published(), 0u);
  EXPECT_FALSE(s.demosaic().kernel_tier().empty());

  auto code = daemon_->stop(SIGTERM, 5s);
  ASSERT_TRUE(code.has_value()) << "polard did not stop within 5 s of SIGTERM";
  EXPECT_EQ(*code, 0) << daemon_->output();
}

// POLAR_KERNEL_TIER for the polard processes this scope starts (they inherit it).
class ScopedKernelTier {
public:
  explicit ScopedKernelTier(const char *value) { ::setenv("POLAR_KERNEL_TIER", value, 1); }
  ~ScopedKernelTier() { ::unsetenv("POLAR_KERNEL_TIER"); }
  ScopedKernelTier(const ScopedKernelTier &) = delete;
  ScopedKernelTier &operator=(const ScopedKernelTier &) = delete;
};

TEST_F(DaemonTest, ComputesOnTheKernelTierChosenAtStartAndLogsAnOverride) {
  const std::string serial = unique_serial("K");
  start_camera(serial);
  const std::string config = write_config(serial);
  {
    // An invalid value is named in the log and changes nothing.
    ScopedKernelTier tier("sse9");
    const Endpoints ep = start_daemon(config);
    ASSERT_FALSE(ep.publish.empty());
    EXPECT_NE(daemon_->output().find("kernels: POLAR_KERNEL_TIER='sse9' is not one of generic, avx2, avx512"),
              std::string::npos)
        << daemon_->output();
    auto code = daemon_->stop(SIGTERM, 5s);
    ASSERT_TRUE(code.has_value());
  }
  // The lowest tier: status and every published header say so.
  ScopedKernelTier tier("generic");
  const Endpoints ep = start_daemon(config);
  ASSERT_FALSE(ep.publish.empty());
  zmq::socket_t sub = subscribe(ep.publish, serial);
  expect_accurate_stream(sub, 2, *daemon_,
                         [](const Received &r) { EXPECT_EQ(r.header.demosaic().kernel_tier(), "generic"); });
  ASSERT_FALSE(HasFatalFailure());
  EXPECT_EQ(status(ep.control).demosaic().kernel_tier(), "generic");
  EXPECT_NE(daemon_->output().find("(generic kernels"), std::string::npos) << daemon_->output();
}

TEST_F(DaemonTest, WithOnePercentPacketLossNoBrokenFrameIsPublishedAndLossesAreCounted) {
  const std::string serial = unique_serial("L");
  start_camera(serial, {"--lost-ratio", "0.01", "--fps", "20"});
  const Endpoints ep = start_daemon(write_config(serial));
  ASSERT_FALSE(ep.publish.empty());
  zmq::socket_t sub = subscribe(ep.publish, serial);
  ASSERT_NO_FATAL_FAILURE(expect_accurate_stream(sub, 12, *daemon_));
  // 320x256 Mono12p is ~90 packets a frame: at 1% most frames lose one. Aravis asks for
  // resends; what it cannot recover is counted, and never published.
  const auto s = status(ep.control);
  const auto &d = s.drops();
  const std::uint64_t failed = d.incomplete_buffers() + d.buffer_timeouts() + d.frame_id_gaps();
  EXPECT_GT(failed, 0u) << "the fake camera dropped packets, yet polard counted no failed buffer";
  EXPECT_GE(s.frames_received(), 12u);
  std::cout << "packet loss 1%: received " << s.frames_received() << ", published " << s.frames_published()
            << ", incomplete " << d.incomplete_buffers() << ", timeouts " << d.buffer_timeouts() << ", id gaps "
            << d.frame_id_gaps() << "\n";
  EXPECT_LE(s.frames_published(), s.frames_received());
}

TEST_F(DaemonTest, ASubscriberThatStopsReadingNeitherGrowsMemoryNorSlowsOthers) {
  const std::string serial = unique_serial("S");
  constexpr int kFps = 20;
  start_camera(serial, {"--fps", std::to_string(kFps)});
  const Endpoints ep = start_daemon(write_config(serial));
  ASSERT_FALSE(ep.publish.empty());

  // The stalled subscriber reads nothing: its receive queue and the TCP buffers fill,
  // then polard's send queue for it (send_hwm) does, and polard drops for it alone.
  zmq::socket_t stalled(context_, zmq::socket_type::sub);
  stalled.set(zmq::sockopt::rcvhwm, 1);
  stalled.set(zmq::sockopt::rcvbuf, 64 * 1024);
  stalled.set(zmq::sockopt::subscribe, serial + "/polar");
  stalled.connect(ep.publish);
  zmq::socket_t reader(context_, zmq::socket_type::sub);
  reader.set(zmq::sockopt::rcvtimeo, 15000);
  reader.set(zmq::sockopt::subscribe, serial + "/polar");
  reader.connect(ep.publish);

  ASSERT_TRUE(test::receive_frame(reader).has_value()) << daemon_->output();
  // Let the stalled subscriber's buffers fill, then measure.
  for (int i = 0; i < 2 * kFps; ++i)
    ASSERT_TRUE(test::receive_frame(reader).has_value()) << daemon_->output();
  const long rss_before = test::resident_kib(daemon_->pid());
  const auto start = std::chrono::steady_clock::now();
  int received = 0;
  std::uint64_t first_sequence = 0, last_sequence = 0;
  while (std::chrono::steady_clock::now() - start < 6s) {
    auto r = test::receive_frame(reader);
    ASSERT_TRUE(r.has_value()) << "the reading subscriber stopped getting frames:\n" << daemon_->output();
    if (!first_sequence)
      first_sequence = r->header.sequence();
    last_sequence = r->header.sequence();
    ++received;
  }
  const long rss_after = test::resident_kib(daemon_->pid());
  std::cout << "stalled subscriber: reader got " << received << " frames in 6 s (camera " << kFps
            << " fps), sequences " << first_sequence << ".." << last_sequence << "; polard RSS " << rss_before
            << " -> " << rss_after << " KiB\n";
  // Every published frame reached the reader: no gaps, whatever the other one does.
  EXPECT_EQ(last_sequence - first_sequence + 1, std::uint64_t(received));
  // Full rate, with a wide margin for a loaded machine (the camera's own pacing, not
  // polard, is what varies there).
  EXPECT_GT(received, 6 * kFps / 2);
  // ~1.3 MB messages at 20 fps: an unbounded queue would grow ~150 MB in 6 s.
  EXPECT_LT(rss_after - rss_before, 32 * 1024) << "polard's memory grew while a subscriber was stalled";
}

int count_entries(const fs::path &dir) {
  int n = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator(dir, ec); it != fs::directory_iterator(); it.increment(ec))
    ++n;
  return n;
}

int thread_count(pid_t pid) { return int(test::proc_status_number(pid, "Threads:")); }

TEST_F(DaemonTest, ResumesAfterTheCameraIsKilledWithoutLeaking) {
  const std::string serial = unique_serial("K");
  start_camera(serial);
  const Endpoints ep = start_daemon(write_config(serial));
  ASSERT_FALSE(ep.publish.empty());
  zmq::socket_t sub = subscribe(ep.publish, serial);
  ASSERT_TRUE(test::receive_frame(sub).has_value()) << daemon_->output();

  const fs::path fds = "/proc/" + std::to_string(daemon_->pid()) + "/fd";
  int fds_before = -1, threads_before = -1;
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    ::kill(camera_->pid(), SIGKILL);
    camera_.reset();
    // Lost: status says so once no frame came for lost_after_s.
    EXPECT_TRUE(wait_until_lost(ep.control)) << daemon_->output();
    start_camera(serial);
    const auto restarted = std::chrono::steady_clock::now();
    // Drain what was queued before the loss, then wait for a frame of the new camera.
    sub.set(zmq::sockopt::rcvtimeo, 200);
    while (test::receive_frame(sub)) {
    }
    sub.set(zmq::sockopt::rcvtimeo, 15000);
    auto r = test::receive_frame(sub);
    ASSERT_TRUE(r.has_value()) << "no frame after the camera came back:\n" << daemon_->output();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - restarted).count();
    EXPECT_LT(seconds, 5.0) << "publishing resumed only after " << seconds << " s";
    EXPECT_TRUE(daemon_->running());
    std::this_thread::sleep_for(500ms); // let torn-down sessions finish releasing
    if (round == 0) {
      fds_before = count_entries(fds);
      threads_before = thread_count(daemon_->pid());
    } else {
      EXPECT_LE(count_entries(fds), fds_before + 2) << "file descriptors grow with reconnects";
      EXPECT_LE(thread_count(daemon_->pid()), threads_before + 1) << "threads grow with reconnects";
    }
  }
  EXPECT_GE(status(ep.control).reconnects(), 3u);
  EXPECT_TRUE(daemon_->stop(SIGTERM, 5s).has_value());
}

TEST_F(DaemonTest, BadConfigsFailWithClearErrors) {
  struct Case {
    std::string text, expected;
  } cases[] = {
      {"[camera]\nserial = X\nbogus = 1\n", "unknown key 'bogus' in [camera]"},
      {"[camera]\nserial = X\n[publish]\ndtype = f64\n", "dtype = 'f64'"},
      {"[camera]\nserial = X\n[demosaic]\nmethod = pfadn\nmodel = /nonexistent.pfadn\n", "/nonexistent.pfadn"},
      {"[camera]\nserial = X\n[publish]\nendpoint = tcp://256.0.0.1:1\n[control]\nendpoint = tcp://127.0.0.1:*\n",
       "[publish]"},
  };
  for (const auto &c : cases) {
    const fs::path path = dir_ / "bad.conf";
    std::ofstream(path) << c.text;
    auto r = test::run_command({binary("daemon/polard"), "--config", path.string()}, 30s);
    EXPECT_EQ(r.exit_code, 1) << r.out;
    EXPECT_NE(r.out.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in:\n" << r.out;
  }
  auto usage = test::run_command({binary("daemon/polard"), "--frobnicate"});
  EXPECT_EQ(usage.exit_code, 2);
  auto check = test::run_command({binary("daemon/polard"), "--check-config", "--config",
                                  std::string(POLAR_SOURCE_DIR) + "/config/demo.conf"});
  EXPECT_EQ(check.exit_code, 0) << check.out;
}

// A reload runs the checks a start runs: a config the next start would refuse (here a
// model file that is not there) is refused at once, naming it, and the running one is kept;
// a good one is applied.
TEST_F(DaemonTest, AReloadRefusesAConfigTheNextStartWouldRefuse) {
  const std::string serial = unique_serial("R");
  start_camera(serial);
  const std::string config = write_config(serial);
  const Endpoints ep = start_daemon(config);
  ASSERT_FALSE(ep.control.empty());
  const std::string original = [&] {
    std::ifstream in(config);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }();
  auto reload = [&] {
    v1::Request r;
    r.set_request_id(7);
    r.mutable_reload_config();
    return control(ep.control, r);
  };

  {
    // A missing model file: the [demosaic] group is already in the file, so say it there.
    std::string text = original;
    const auto at = text.find("method = bilinear");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, std::string("method = bilinear").size(), "method = pfadn\nmodel = /nonexistent.pfadn");
    std::ofstream(config) << text;
  }
  const v1::Reply refused = reload();
  ASSERT_TRUE(refused.has_error()) << refused.DebugString();
  EXPECT_EQ(refused.error().code(), v1::ERROR_CODE_INVALID_VALUE);
  EXPECT_NE(refused.error().message().find("/nonexistent.pfadn"), std::string::npos) << refused.error().message();
  EXPECT_NE(refused.error().message().find("running config is kept"), std::string::npos) << refused.error().message();
  EXPECT_EQ(status(ep.control).demosaic().method(), "bilinear");

  std::ofstream(config) << original << "[log]\nlevel = debug\n";
  const v1::Reply applied = reload();
  ASSERT_TRUE(applied.has_reload_config()) << applied.DebugString();
  EXPECT_TRUE(applied.reload_config().applied());
}

// What a client sets lasts while polard runs, across a camera that reboots (its registers
// back to their defaults), and not past polard: a restart opens the camera as the config
// says, and the config's flips default to false (config/polard.conf.example, [camera]).
TEST_F(DaemonTest, ASetFeatureOutlivesACameraRebootButNotARestartOfPolard) {
  const std::string serial = unique_serial("F");
  start_camera(serial);
  const std::string config = write_config(serial);
  Endpoints ep = start_daemon(config);
  ASSERT_FALSE(ep.publish.empty());
  zmq::socket_t sub = subscribe(ep.publish, serial);
  auto first = test::receive_frame(sub);
  ASSERT_TRUE(first.has_value()) << daemon_->output();
  ASSERT_FALSE(first->header.roi().reverse_x());
  const auto unreversed_dx = first->header.mosaic_phase().dx();

  v1::Request set;
  set.set_request_id(3);
  set.mutable_set_feature()->set_name("ReverseX");
  set.mutable_set_feature()->mutable_value()->set_bool_value(true);
  const v1::Reply answer = control(ep.control, set);
  ASSERT_FALSE(answer.has_error()) << answer.DebugString();
  // A flip while streaming: the stream restarts and the mosaic phase follows it.
  auto wait_for_flip = [&](bool reversed) -> std::optional<Received> {
    for (int i = 0; i < 40; ++i) {
      auto r = test::receive_frame(sub);
      if (!r)
        return std::nullopt;
      if (r->header.roi().reverse_x() == reversed)
        return r;
    }
    return std::nullopt;
  };
  auto flipped = wait_for_flip(true);
  ASSERT_TRUE(flipped.has_value()) << "no frame with ReverseX after the set:\n" << daemon_->output();
  EXPECT_NE(flipped->header.mosaic_phase().dx(), unreversed_dx) << "a flip of an even width moves the phase";

  // The camera reboots: a new fake camera starts with ReverseX false, polard opens it as the
  // client left it.
  ::kill(camera_->pid(), SIGKILL);
  camera_.reset();
  ASSERT_TRUE(wait_until_lost(ep.control)) << daemon_->output();
  start_camera(serial);
  sub.set(zmq::sockopt::rcvtimeo, 200);
  while (test::receive_frame(sub)) {
  }
  sub.set(zmq::sockopt::rcvtimeo, 15000);
  auto after_reboot = test::receive_frame(sub);
  ASSERT_TRUE(after_reboot.has_value()) << "no frame after the camera came back:\n" << daemon_->output();
  EXPECT_TRUE(after_reboot->header.roi().reverse_x()) << "the client's ReverseX was lost at the reconnect";

  // polard restarts; the camera still has ReverseX set, the config does not.
  ASSERT_TRUE(daemon_->stop(SIGTERM, 5s).has_value());
  ep = start_daemon(config);
  ASSERT_FALSE(ep.publish.empty());
  zmq::socket_t again = subscribe(ep.publish, serial);
  auto restarted = test::receive_frame(again);
  ASSERT_TRUE(restarted.has_value()) << daemon_->output();
  EXPECT_FALSE(restarted->header.roi().reverse_x()) << "a ReverseX a client set outlived polard";
  EXPECT_EQ(restarted->header.mosaic_phase().dx(), unreversed_dx);
}

TEST_F(DaemonTest, MalformedControlRequestsGetErrorsAndTheDaemonKeepsRunning) {
  const std::string serial = unique_serial("M");
  start_camera(serial);
  const Endpoints ep = start_daemon(write_config(serial));
  ASSERT_FALSE(ep.control.empty());
  zmq::socket_t dealer(context_, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::rcvtimeo, 5000);
  dealer.connect(ep.control);
  for (const std::string &garbage : {std::string("\xff\xfe garbage"), std::string(), std::string(1000, '\x0a')}) {
    std::array<zmq::const_buffer, 2> parts = {zmq::buffer(std::string_view()), zmq::buffer(garbage)};
    ASSERT_TRUE(zmq::send_multipart(dealer, parts));
    std::vector<zmq::message_t> reply;
    ASSERT_TRUE(zmq::recv_multipart(dealer, std::back_inserter(reply)));
    v1::Reply r;
    ASSERT_TRUE(r.ParseFromArray(reply.back().data(), int(reply.back().size())));
    EXPECT_TRUE(r.has_error());
  }
  v1::Request bad_feature;
  bad_feature.mutable_set_feature()->set_name("SelfDestruct");
  bad_feature.mutable_set_feature()->mutable_value()->set_int_value(1);
  EXPECT_EQ(control(ep.control, bad_feature).error().code(), v1::ERROR_CODE_UNKNOWN_FEATURE);
  v1::Request bad_value;
  bad_value.mutable_set_feature()->set_name("ExposureTime");
  bad_value.mutable_set_feature()->mutable_value()->set_float_value(-5.0);
  EXPECT_EQ(control(ep.control, bad_value).error().code(), v1::ERROR_CODE_INVALID_VALUE);
  v1::Request good;
  good.mutable_set_feature()->set_name("ExposureTime");
  good.mutable_set_feature()->mutable_value()->set_float_value(5000.0);
  const auto set = control(ep.control, good);
  EXPECT_FALSE(set.has_error()) << set.error().message();
  EXPECT_TRUE(daemon_->running());
  EXPECT_EQ(status(ep.control).state(), v1::CAMERA_STATE_STREAMING);

  v1::Request snap;
  snap.mutable_snapshot();
  zmq::socket_t s(context_, zmq::socket_type::dealer);
  s.set(zmq::sockopt::rcvtimeo, 10000);
  s.set(zmq::sockopt::linger, 0);
  s.connect(ep.control);
  std::string bytes;
  snap.SerializeToString(&bytes);
  std::array<zmq::const_buffer, 2> parts = {zmq::buffer(std::string_view()), zmq::buffer(bytes)};
  ASSERT_TRUE(zmq::send_multipart(s, parts));
  std::vector<zmq::message_t> reply;
  ASSERT_TRUE(zmq::recv_multipart(s, std::back_inserter(reply)));
  ASSERT_GE(reply.size(), 2u);
  v1::Reply r;
  ASSERT_TRUE(r.ParseFromArray(reply[1].data(), int(reply[1].size())));
  ASSERT_TRUE(r.has_snapshot()) << r.DebugString();
  EXPECT_GE(r.snapshot().header().planes_size(), 6) << "raw mosaic + all planes";
  EXPECT_EQ(reply.size(), std::size_t(2 + r.snapshot().header().planes_size()));
}

} // namespace
} // namespace polar
