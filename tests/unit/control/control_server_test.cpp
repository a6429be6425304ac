// ControlServer with real ZeroMQ sockets (ROUTER on tcp://127.0.0.1:*, DEALER/REQ
// clients): status round trips, every malformed request answered with an Error (or, over
// the size limit, dropped by libzmq) without harming later requests, snapshots answered
// asynchronously without stalling other clients, BUSY and TIMEOUT, handler failures, and
// a prompt, safe shutdown.
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "control/control_server.h"
#include "random_frames.h"
#include "zmq_receive.h"

namespace {

using namespace polar;
using namespace polar::control;
using namespace std::chrono_literals;
using test::receive;

// The daemon side, scripted by the tests.
class FakeHandler : public ControlHandler {
public:
  std::atomic<int> status_calls{0};
  std::atomic<bool> throw_in_status{false};
  std::atomic<bool> drop_snapshots{false};
  std::atomic<bool> throw_in_snapshot{false};
  std::atomic<bool> snapshot_at_once{false}; // answer with an empty-planes error at once
  std::atomic<bool> camera_away{false};      // snapshot_expired says UNAVAILABLE

  v1::StatusReply status() override {
    if (throw_in_status)
      throw std::runtime_error("status exploded");
    v1::StatusReply r;
    r.set_state(v1::CAMERA_STATE_STREAMING);
    r.set_daemon_version("test-1");
    r.set_frames_received(std::uint64_t(++status_calls));
    return r;
  }
  void get_features(const v1::GetFeatureRequest &request, Completion<v1::GetFeatureReply> done) override {
    v1::GetFeatureReply reply;
    for (const auto &name : request.names()) {
      if (name == "NoSuchFeature")
        return done(ControlError{v1::ERROR_CODE_UNKNOWN_FEATURE, "no feature NoSuchFeature", name});
      auto *f = reply.add_features();
      f->set_name(name);
      f->mutable_value()->set_float_value(double(name.size()));
    }
    done(std::move(reply));
  }
  void set_feature(const v1::SetFeatureRequest &request, Completion<v1::SetFeatureReply> done) override {
    v1::SetFeatureReply reply;
    reply.mutable_feature()->set_name(request.name());
    *reply.mutable_feature()->mutable_value() = request.value();
    done(std::move(reply));
  }
  void reload_config(const v1::ReloadConfigRequest &request, Completion<v1::ReloadConfigReply> done) override {
    // Answered later from another thread, as a daemon would after re-reading the file.
    std::thread([dry = request.dry_run(), d = std::move(done)]() mutable {
      std::this_thread::sleep_for(20ms);
      v1::ReloadConfigReply reply;
      reply.set_applied(!dry);
      reply.add_changed_keys("demosaic.method");
      d(std::move(reply));
    }).detach();
  }
  void snapshot(Completion<SnapshotFrame> done) override {
    if (throw_in_snapshot)
      throw std::runtime_error("snapshot exploded");
    if (drop_snapshots)
      return; // `done` dies unanswered
    if (snapshot_at_once)
      return done(ControlError{v1::ERROR_CODE_UNAVAILABLE, "camera not open", {}});
    std::lock_guard lock(mutex_);
    snapshots_.push_back(std::move(done));
    cv_.notify_all();
  }

  ControlError snapshot_expired(std::chrono::milliseconds timeout) override {
    if (camera_away)
      return ControlError{v1::ERROR_CODE_UNAVAILABLE,
                          "no frame within " + std::to_string(timeout.count()) + " ms: the camera is Reopening", {}};
    return ControlHandler::snapshot_expired(timeout);
  }

  // Waits until `n` snapshots are pending in the handler.
  bool wait_snapshots(std::size_t n, std::chrono::milliseconds timeout = 3000ms) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return snapshots_.size() >= n; });
  }
  std::optional<Completion<SnapshotFrame>> take_snapshot() {
    std::lock_guard lock(mutex_);
    if (snapshots_.empty())
      return std::nullopt;
    auto c = std::move(snapshots_.front());
    snapshots_.pop_front();
    return c;
  }

private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Completion<SnapshotFrame>> snapshots_;
};

class Client {
public:
  Client(zmq::context_t &ctx, const std::string &endpoint, zmq::socket_type type = zmq::socket_type::dealer)
      : socket_(ctx, type) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.connect(endpoint);
  }
  void send_parts(const std::vector<std::string> &parts) {
    for (std::size_t i = 0; i < parts.size(); ++i)
      socket_.send(zmq::buffer(parts[i]), i + 1 < parts.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
  void send(const v1::Request &request) { send_parts({"", request.SerializeAsString()}); }
  // The reply parts after the empty delimiter.
  std::optional<std::vector<zmq::message_t>> receive_parts(std::chrono::milliseconds timeout = 3000ms) {
    auto parts = receive(socket_, timeout);
    if (!parts)
      return std::nullopt;
    EXPECT_GE(parts->size(), 2u);
    EXPECT_EQ(parts->front().size(), 0u) << "the envelope's empty delimiter comes back";
    parts->erase(parts->begin());
    return parts;
  }
  std::optional<v1::Reply> reply(std::chrono::milliseconds timeout = 3000ms) {
    auto parts = receive_parts(timeout);
    if (!parts || parts->empty())
      return std::nullopt;
    v1::Reply r;
    EXPECT_TRUE(r.ParseFromArray(parts->front().data(), int(parts->front().size())));
    return r;
  }
  zmq::socket_t &socket() { return socket_; }

private:
  zmq::socket_t socket_;
};

v1::Request status_request(std::uint64_t id) {
  v1::Request r;
  r.set_request_id(id);
  r.set_client("control_server_test");
  r.mutable_status();
  return r;
}

v1::Request snapshot_request(std::uint64_t id, std::uint32_t timeout_ms = 5000, std::vector<v1::PlaneKind> planes = {}) {
  v1::Request r;
  r.set_request_id(id);
  r.mutable_snapshot()->set_timeout_ms(timeout_ms);
  for (auto p : planes)
    r.mutable_snapshot()->add_planes(p);
  return r;
}

// A frame with reproducible values; RAW holds 12-bit codes.
SnapshotFrame make_snapshot_frame(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  auto planes = std::make_shared<PolarPlanes>();
  planes->resize(w, h);
  for (ImageF *img : {&planes->s0, &planes->s1, &planes->s2, &planes->aolp, &planes->dolp})
    for (auto &v : img->span())
      v = u(rng);
  auto raw = std::make_shared<ImageF>(w, h);
  test::fill_random_codes(*raw, 12, rng);
  SnapshotFrame f;
  f.header.set_camera_serial("SNAP1");
  f.header.set_frame_id(77);
  f.header.set_pixel_bits(12);
  f.source = publish::PlaneSource{planes, raw, 12};
  return f;
}

class ControlServerTest : public ::testing::Test {
protected:
  void start(ControlServerOptions options = {}, std::string endpoint = "tcp://127.0.0.1:*") {
    ControlConfig config;
    config.endpoint = std::move(endpoint);
    auto s = ControlServer::start(ctx, config, handler, options);
    ASSERT_TRUE(s.ok()) << s.message();
    server = std::move(s).value();
  }
  void expect_status_works(Client &client, std::uint64_t id) {
    client.send(status_request(id));
    auto r = client.reply();
    ASSERT_TRUE(r.has_value()) << "no status reply";
    EXPECT_EQ(r->request_id(), id);
    ASSERT_TRUE(r->has_status()) << r->DebugString();
    EXPECT_EQ(r->status().daemon_version(), "test-1");
  }

  // Waits until the server has read `n` requests.
  bool wait_requests(std::uint64_t n, std::chrono::milliseconds timeout = 5000ms) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (server->counters().requests < n)
      if (std::chrono::steady_clock::now() > end)
        return false;
      else
        std::this_thread::sleep_for(5ms);
    return true;
  }
  bool wait_bytes_held(std::uint64_t n, std::chrono::milliseconds timeout = 3000ms) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (server->counters().reply_bytes_held != n)
      if (std::chrono::steady_clock::now() > end)
        return false;
      else
        std::this_thread::sleep_for(5ms);
    return true;
  }

  zmq::context_t ctx;
  FakeHandler handler;
  std::unique_ptr<ControlServer> server;
};

TEST_F(ControlServerTest, StatusRoundTripsOverDealerReqAndBareDealer) {
  start();
  ASSERT_EQ(server->endpoint().rfind("tcp://127.0.0.1:", 0), 0u) << server->endpoint();
  EXPECT_EQ(server->endpoint().find('*'), std::string::npos);

  Client dealer(ctx, server->endpoint());
  expect_status_works(dealer, 41);

  // REQ adds and strips the empty delimiter itself.
  zmq::socket_t req(ctx, zmq::socket_type::req);
  req.set(zmq::sockopt::linger, 0);
  req.connect(server->endpoint());
  req.send(zmq::buffer(status_request(42).SerializeAsString()));
  auto parts = receive(req, 3000ms);
  ASSERT_TRUE(parts.has_value());
  ASSERT_EQ(parts->size(), 1u);
  v1::Reply r;
  ASSERT_TRUE(r.ParseFromArray((*parts)[0].data(), int((*parts)[0].size())));
  EXPECT_EQ(r.request_id(), 42u);
  EXPECT_TRUE(r.has_status());

  // A DEALER without the delimiter gets the reply back the same way.
  dealer.send_parts({status_request(43).SerializeAsString()});
  auto bare = receive(dealer.socket(), 3000ms);
  ASSERT_TRUE(bare.has_value());
  ASSERT_EQ(bare->size(), 1u);
  ASSERT_TRUE(r.ParseFromArray((*bare)[0].data(), int((*bare)[0].size())));
  EXPECT_EQ(r.request_id(), 43u);
  EXPECT_TRUE(r.has_status());
  EXPECT_EQ(handler.status_calls.load(), 3);
}

struct Malformed {
  std::string name;
  std::vector<std::string> parts; // as the DEALER sends them
  v1::ErrorCode code;
  std::uint64_t request_id;
  std::string field;   // expected Error.field ("" = not checked)
  std::string message; // a substring of Error.message
};

std::vector<Malformed> malformed_requests() {
  auto bytes = [](const v1::Request &r) { return r.SerializeAsString(); };
  std::vector<Malformed> m;
  m.push_back({"garbage", {"", std::string(8, '\xff')}, v1::ERROR_CODE_BAD_REQUEST, 0, "", "not a polar.v1.Request"});
  m.push_back({"empty request part", {"", ""}, v1::ERROR_CODE_BAD_REQUEST, 0, "", "empty"});
  m.push_back({"delimiter only", {""}, v1::ERROR_CODE_BAD_REQUEST, 0, "", "got 0"});
  m.push_back({"two request parts", {"", bytes(status_request(1)), bytes(status_request(2))},
               v1::ERROR_CODE_BAD_REQUEST, 0, "", "got 2"});
  std::vector<std::string> many(40, "x");
  many.front() = "";
  m.push_back({"too many parts", many, v1::ERROR_CODE_BAD_REQUEST, 0, "", "more than"});
  {
    v1::Request r;
    r.set_request_id(7);
    m.push_back({"body not set", {"", bytes(r)}, v1::ERROR_CODE_UNSUPPORTED, 7, "body", "status, snapshot"});
    // A request kind from the future: oneof field 20, length-delimited, empty.
    m.push_back({"unknown oneof", {"", bytes(r) + std::string("\xa2\x01\x00", 3)}, v1::ERROR_CODE_UNSUPPORTED, 7,
                 "body", ""});
  }
  {
    v1::Request r = status_request(8);
    r.set_client("bad \xc3\x28 utf-8");
    m.push_back({"invalid utf-8", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 0, "", "parse"});
  }
  {
    v1::Request r;
    r.set_request_id(9);
    r.mutable_get_feature();
    m.push_back({"no feature names", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 9, "get_feature.names", "1 to 64"});
    for (int i = 0; i < 65; ++i)
      r.mutable_get_feature()->add_names("Gain");
    m.push_back({"65 feature names", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 9, "get_feature.names", "65"});
  }
  {
    v1::Request r;
    r.set_request_id(10);
    r.mutable_get_feature()->add_names("Gain");
    r.mutable_get_feature()->add_names(std::string(300, 'A'));
    m.push_back({"long feature name", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 10, "get_feature.names[1]", "300"});
    r.mutable_get_feature()->set_names(1, "Exposure;rm -rf");
    m.push_back({"bad feature name", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 10, "get_feature.names[1]", "letters"});
    r.mutable_get_feature()->set_names(1, "NoSuchFeature");
    m.push_back({"unknown feature (handler)", {"", bytes(r)}, v1::ERROR_CODE_UNKNOWN_FEATURE, 10, "NoSuchFeature", ""});
  }
  {
    v1::Request r;
    r.set_request_id(11);
    r.mutable_set_feature()->set_name("ExposureTime");
    m.push_back({"set without value", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 11, "set_feature.value", "int_value"});
    r.mutable_set_feature()->mutable_value()->set_string_value(std::string(5000, 'x'));
    m.push_back({"long string value", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 11, "set_feature.value.string_value",
                 "4096"});
    r.mutable_set_feature()->mutable_value()->set_float_value(std::numeric_limits<double>::quiet_NaN());
    m.push_back({"NaN value", {"", bytes(r)}, v1::ERROR_CODE_INVALID_VALUE, 11, "set_feature.value.float_value",
                 "finite"});
    r.mutable_set_feature()->set_name("");
    m.push_back({"set without name", {"", bytes(r)}, v1::ERROR_CODE_BAD_REQUEST, 11, "set_feature.name", "empty"});
  }
  m.push_back({"snapshot timeout too long", {"", bytes(snapshot_request(12, 40000))}, v1::ERROR_CODE_BAD_REQUEST, 12,
               "snapshot.timeout_ms", "30000"});
  m.push_back({"snapshot unknown plane", {"", bytes(snapshot_request(13, 100, {v1::PlaneKind(99)}))},
               v1::ERROR_CODE_BAD_REQUEST, 13, "snapshot.planes[0]", "99"});
  m.push_back({"snapshot duplicate plane",
               {"", bytes(snapshot_request(14, 100, {v1::PLANE_KIND_AOLP, v1::PLANE_KIND_DOLP, v1::PLANE_KIND_AOLP}))},
               v1::ERROR_CODE_BAD_REQUEST, 14, "snapshot.planes[2]", "twice"});
  return m;
}

TEST_F(ControlServerTest, EveryMalformedRequestGetsAnErrorNamingTheProblem) {
  start();
  Client client(ctx, server->endpoint());
  for (const auto &c : malformed_requests()) {
    SCOPED_TRACE(c.name);
    client.send_parts(c.parts);
    auto r = client.reply();
    ASSERT_TRUE(r.has_value()) << "no reply";
    ASSERT_TRUE(r->has_error()) << r->DebugString();
    EXPECT_EQ(r->error().code(), c.code) << r->error().message();
    EXPECT_EQ(r->request_id(), c.request_id);
    if (!c.field.empty()) {
      EXPECT_EQ(r->error().field(), c.field) << r->error().message();
    }
    EXPECT_NE(r->error().message().find(c.message), std::string::npos) << r->error().message();
    EXPECT_FALSE(r->error().message().empty());
  }
  expect_status_works(client, 100);
  EXPECT_GE(server->counters().bad_requests, 15u);
}

TEST_F(ControlServerTest, RandomBytesAlwaysGetExactlyOneReply) {
  start();
  handler.snapshot_at_once = true; // a blob that happens to parse as a snapshot must not wait
  Client client(ctx, server->endpoint());
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> len(1, 300), byte(0, 255);
  for (int i = 0; i < 300; ++i) {
    std::string blob(std::size_t(len(rng)), '\0');
    for (auto &ch : blob)
      ch = char(byte(rng));
    client.send_parts({"", blob});
    auto r = client.reply();
    const auto c = server->counters();
    ASSERT_TRUE(r.has_value()) << "blob " << i << " (" << blob.size() << " bytes): no reply; the server has read "
                               << c.requests << " requests and answered " << c.errors << " with an error";
  }
  EXPECT_FALSE(client.reply(100ms).has_value()) << "one reply per request";
  expect_status_works(client, 5);
}

TEST_F(ControlServerTest, OversizedRequestIsDroppedByZeroMqAndTheServerCarriesOn) {
  start();
  Client big(ctx, server->endpoint());
  expect_status_works(big, 1);
  big.send_parts({"", std::string(3 << 20, 'z')});
  EXPECT_FALSE(big.reply(500ms).has_value()) << "libzmq drops a part over ZMQ_MAXMSGSIZE without a reply";

  Client other(ctx, server->endpoint());
  expect_status_works(other, 2);
  // The dropped client reconnects by itself and is served again.
  expect_status_works(big, 3);
}

TEST_F(ControlServerTest, OversizedRequestOverInprocGetsBadRequest) {
  // inproc bypasses libzmq's size check; the server's own check answers instead.
  start({}, "inproc://control-oversized");
  Client client(ctx, "inproc://control-oversized");
  client.send_parts({"", std::string(3 << 20, 'z')});
  auto r = client.reply();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_BAD_REQUEST);
  EXPECT_NE(r->error().message().find("over the limit of 65536"), std::string::npos) << r->error().message();
  expect_status_works(client, 9);
}

TEST_F(ControlServerTest, FeatureAndReloadRequestsReachTheHandler) {
  start();
  Client client(ctx, server->endpoint());
  v1::Request get;
  get.set_request_id(21);
  get.mutable_get_feature()->add_names("ExposureTime");
  get.mutable_get_feature()->add_names("Gain");
  client.send(get);
  auto r = client.reply();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->has_get_feature()) << r->DebugString();
  EXPECT_EQ(r->request_id(), 21u);
  ASSERT_EQ(r->get_feature().features_size(), 2);
  EXPECT_EQ(r->get_feature().features(0).name(), "ExposureTime");
  EXPECT_EQ(r->get_feature().features(1).name(), "Gain");

  v1::Request set;
  set.set_request_id(22);
  set.mutable_set_feature()->set_name("Gain");
  set.mutable_set_feature()->mutable_value()->set_float_value(6.5);
  client.send(set);
  r = client.reply();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->has_set_feature()) << r->DebugString();
  EXPECT_EQ(r->set_feature().feature().value().float_value(), 6.5);

  v1::Request reload;
  reload.set_request_id(23);
  reload.mutable_reload_config()->set_dry_run(true);
  client.send(reload);
  r = client.reply();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->has_reload_config()) << r->DebugString();
  EXPECT_EQ(r->request_id(), 23u);
  EXPECT_FALSE(r->reload_config().applied());
}

TEST_F(ControlServerTest, SlowSnapshotDoesNotBlockOtherClientsAndArrivesWithItsPlanes) {
  start();
  Client a(ctx, server->endpoint()), b(ctx, server->endpoint());
  a.send(snapshot_request(31, 10000));
  ASSERT_TRUE(handler.wait_snapshots(1));

  // While A waits for a frame, B is served.
  for (std::uint64_t id = 1; id <= 3; ++id)
    expect_status_works(b, id);
  EXPECT_FALSE(a.reply(50ms).has_value());

  // The "pipeline" completes the snapshot from its own thread.
  const SnapshotFrame frame = make_snapshot_frame(10, 6, 3);
  auto done = handler.take_snapshot();
  ASSERT_TRUE(done.has_value());
  EXPECT_FALSE(done->expired());
  EXPECT_EQ(done->snapshot_planes().size(), 6u);
  std::thread([d = std::move(*done), frame]() mutable { d(frame); }).join();

  auto parts = a.receive_parts();
  ASSERT_TRUE(parts.has_value());
  ASSERT_EQ(parts->size(), 7u) << "[Reply] + six planes";
  v1::Reply r;
  ASSERT_TRUE(r.ParseFromArray((*parts)[0].data(), int((*parts)[0].size())));
  EXPECT_EQ(r.request_id(), 31u);
  ASSERT_TRUE(r.has_snapshot()) << r.DebugString();
  const auto &h = r.snapshot().header();
  EXPECT_EQ(h.sequence(), 1u);
  EXPECT_EQ(h.camera_serial(), "SNAP1");
  EXPECT_EQ(h.frame_id(), 77u);
  EXPECT_EQ(h.decimation(), 1u);
  ASSERT_EQ(h.planes_size(), 6);
  const v1::PlaneKind order[] = {v1::PLANE_KIND_RAW, v1::PLANE_KIND_INTENSITY, v1::PLANE_KIND_AOLP,
                                 v1::PLANE_KIND_DOLP, v1::PLANE_KIND_S1,       v1::PLANE_KIND_S2};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(h.planes(i).kind(), order[i]);
    EXPECT_EQ((*parts)[std::size_t(i) + 1].size(), h.planes(i).byte_size());
  }
  // RAW: U16 sensor codes, scale 1/4095.
  EXPECT_EQ(h.planes(0).dtype(), v1::PLANE_DTYPE_U16);
  EXPECT_DOUBLE_EQ(h.planes(0).scale(), 1.0 / 4095);
  for (std::size_t i = 0; i < frame.source.raw->size(); ++i) {
    std::uint16_t code;
    std::memcpy(&code, (*parts)[1].data<char>() + 2 * i, 2);
    ASSERT_EQ(double(code), std::round(double(frame.source.raw->data()[i]) * 4095)) << i;
  }
  // The others: F32, bit-exact.
  EXPECT_EQ(h.planes(2).dtype(), v1::PLANE_DTYPE_F32);
  EXPECT_EQ(std::memcmp((*parts)[2].data(), frame.source.planes->s0.data(), frame.source.planes->s0.bytes()), 0);
  EXPECT_EQ(std::memcmp((*parts)[3].data(), frame.source.planes->aolp.data(), frame.source.planes->aolp.bytes()), 0);

  // A second snapshot with chosen planes counts on.
  a.send(snapshot_request(32, 10000, {v1::PLANE_KIND_DOLP}));
  ASSERT_TRUE(handler.wait_snapshots(1));
  (*handler.take_snapshot())(make_snapshot_frame(4, 2, 4));
  parts = a.receive_parts();
  ASSERT_TRUE(parts.has_value());
  ASSERT_EQ(parts->size(), 2u);
  ASSERT_TRUE(r.ParseFromArray((*parts)[0].data(), int((*parts)[0].size())));
  EXPECT_EQ(r.snapshot().header().sequence(), 2u);
  EXPECT_EQ(r.snapshot().header().planes(0).kind(), v1::PLANE_KIND_DOLP);
  EXPECT_EQ(server->counters().snapshots, 2u);
}

TEST_F(ControlServerTest, SnapshotsBeyondThePendingLimitAreBusy) {
  ControlServerOptions options;
  options.max_pending_snapshots = 2;
  start(options);
  Client client(ctx, server->endpoint());
  client.send(snapshot_request(1));
  client.send(snapshot_request(2));
  ASSERT_TRUE(handler.wait_snapshots(2));
  client.send(snapshot_request(3));
  auto r = client.reply();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->request_id(), 3u);
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_BUSY) << r->error().message();

  for (std::uint64_t id = 1; id <= 2; ++id) {
    (*handler.take_snapshot())(make_snapshot_frame(4, 2, unsigned(id)));
    auto parts = client.receive_parts();
    ASSERT_TRUE(parts.has_value());
    ASSERT_TRUE(r->ParseFromArray((*parts)[0].data(), int((*parts)[0].size())));
    EXPECT_EQ(r->request_id(), id);
    EXPECT_TRUE(r->has_snapshot());
  }
  // Slots are free again.
  client.send(snapshot_request(4));
  ASSERT_TRUE(handler.wait_snapshots(1));
  EXPECT_FALSE(client.reply(100ms).has_value());
  EXPECT_EQ(server->counters().busy, 1u);
}

TEST_F(ControlServerTest, SnapshotWithoutAFrameTimesOutAndLateAnswersAreIgnored) {
  start();
  Client client(ctx, server->endpoint());
  client.send(snapshot_request(51, 150));
  ASSERT_TRUE(handler.wait_snapshots(1));
  auto r = client.reply();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->request_id(), 51u);
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_TIMEOUT);

  auto late = handler.take_snapshot();
  ASSERT_TRUE(late.has_value());
  EXPECT_TRUE(late->expired());
  (*late)(make_snapshot_frame(4, 2, 1));
  EXPECT_FALSE(client.reply(300ms).has_value()) << "one reply per request";
  expect_status_works(client, 52);
}

TEST_F(ControlServerTest, HandlerFailuresAreAnsweredAsInternal) {
  start();
  Client client(ctx, server->endpoint());

  handler.throw_in_status = true;
  client.send(status_request(61));
  auto r = client.reply();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_INTERNAL);
  EXPECT_NE(r->error().message().find("status exploded"), std::string::npos);
  handler.throw_in_status = false;

  handler.throw_in_snapshot = true;
  client.send(snapshot_request(62));
  r = client.reply();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->request_id(), 62u);
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_INTERNAL);
  EXPECT_NE(r->error().message().find("snapshot exploded"), std::string::npos);
  EXPECT_FALSE(client.reply(200ms).has_value()) << "exactly one reply";
  handler.throw_in_snapshot = false;

  handler.drop_snapshots = true;
  client.send(snapshot_request(63));
  r = client.reply();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->request_id(), 63u);
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_INTERNAL);
  EXPECT_NE(r->error().message().find("without answering"), std::string::npos);
  handler.drop_snapshots = false;

  // A snapshot frame without the RAW it needs is the daemon's bug: INTERNAL, named.
  client.send(snapshot_request(64));
  ASSERT_TRUE(handler.wait_snapshots(1));
  SnapshotFrame no_raw = make_snapshot_frame(4, 2, 1);
  no_raw.source.raw.reset();
  (*handler.take_snapshot())(no_raw);
  r = client.reply();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_INTERNAL);
  EXPECT_NE(r->error().message().find("'raw'"), std::string::npos) << r->error().message();
  expect_status_works(client, 65);
}

TEST_F(ControlServerTest, ShutdownIsPromptWithPendingRequestsAndLateCompletionsAreHarmless) {
  start();
  Client client(ctx, server->endpoint());
  client.send(snapshot_request(71, 30000));
  ASSERT_TRUE(handler.wait_snapshots(1));
  auto pending = handler.take_snapshot();
  ASSERT_TRUE(pending.has_value());

  const auto t0 = std::chrono::steady_clock::now();
  server.reset();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 2.0) << "the destructor must not wait for pending requests";

  EXPECT_TRUE(pending->expired());
  (*pending)(make_snapshot_frame(4, 2, 1)); // no server any more: nothing happens
  EXPECT_FALSE(client.reply(100ms).has_value());
}

TEST_F(ControlServerTest, TenThousandPipelinedRequestsFromOneSocketAreAllAnswered) {
  start();
  Client client(ctx, server->endpoint());
  constexpr std::uint64_t kRequests = 10000;
  for (std::uint64_t id = 1; id <= kRequests; ++id)
    client.send(status_request(id));
  std::vector<bool> seen(kRequests + 1, false);
  std::uint64_t replies = 0, errors = 0;
  while (replies < kRequests) {
    auto r = client.reply(5000ms);
    if (!r)
      break;
    ASSERT_GE(r->request_id(), 1u);
    ASSERT_LE(r->request_id(), kRequests);
    EXPECT_FALSE(seen[r->request_id()]) << "request " << r->request_id() << " answered twice";
    seen[r->request_id()] = true;
    ++replies;
    errors += r->has_error();
  }
  EXPECT_EQ(replies, kRequests) << "every request is answered (a reply or an error), none vanish";
  EXPECT_EQ(errors, 0u) << "10,000 status replies fit in the default per-client limit";
  const auto c = server->counters();
  EXPECT_EQ(c.requests_discarded, 0u);
  EXPECT_EQ(c.replies_undeliverable, 0u);
  EXPECT_GT(c.peak_reply_bytes_held, 0u);
  EXPECT_TRUE(wait_bytes_held(0)) << "all read: nothing held";
}

// inproc: what the client has not read stays in the server's pipe, so the test controls
// exactly what is held (tcp would add kernel buffers in between).
TEST_F(ControlServerTest, AClientThatDoesNotReadGetsBusyNamingItsLimitThenIsCutOffAndCounted) {
  ControlServerOptions options;
  options.reply_limits.client_bytes = 20000;
  options.reply_limits.client_error_bytes = 4000;
  start(options, "inproc://backpressure-client");
  Client reader(ctx, server->endpoint()), idle(ctx, server->endpoint());
  constexpr std::uint64_t kRequests = 80;
  for (std::uint64_t id = 1; id <= kRequests; ++id)
    idle.send(status_request(id));
  ASSERT_TRUE(wait_requests(kRequests));
  // While it holds its share, another client is served as usual.
  expect_status_works(reader, 1000);
  auto held = server->counters();
  EXPECT_LE(held.reply_bytes_held, 20000u + 4000u + 4000u) << "its replies, its BUSY errors, the reader's reply";
  EXPECT_GT(held.requests_discarded, 0u);
  EXPECT_EQ(held.clients_cut_off, 1u);

  std::uint64_t statuses = 0, busy = 0, last_status = 0;
  std::vector<bool> seen(kRequests + 1, false);
  while (auto r = idle.reply(300ms)) {
    ASSERT_LE(r->request_id(), kRequests);
    seen[r->request_id()] = true;
    if (r->has_status()) {
      ++statuses;
      last_status = r->request_id();
      EXPECT_EQ(busy, 0u) << "replies come in order: statuses, then BUSY";
    } else {
      ASSERT_TRUE(r->has_error());
      EXPECT_EQ(r->error().code(), v1::ERROR_CODE_BUSY);
      EXPECT_NE(r->error().message().find("the limit per client is 20000 bytes"), std::string::npos)
          << r->error().message();
      ++busy;
    }
  }
  EXPECT_GT(statuses, 5u);
  EXPECT_GT(busy, 0u) << "the first request over the limit is told so";
  EXPECT_GT(last_status, 0u);
  const auto c = server->counters();
  EXPECT_EQ(statuses + busy + c.requests_discarded, kRequests) << "answered, refused or counted: none vanish";
  EXPECT_EQ(c.busy, busy) << "each BUSY the client read is counted";
  // Having read, it is served again.
  expect_status_works(idle, 5000);
  EXPECT_TRUE(wait_bytes_held(0));
  EXPECT_EQ(server->counters().clients_holding, 0u);
}

TEST_F(ControlServerTest, TheGlobalLimitRefusesSnapshotsWithBusyAndClientsThatLeaveGiveTheirBytesBack) {
  ControlServerOptions options;
  options.reply_limits.global_bytes = 200000;
  options.reply_limits.client_bytes = 190000;
  start(options, "inproc://backpressure-global");
  auto idle = std::make_unique<Client>(ctx, server->endpoint());
  Client other(ctx, server->endpoint());
  // 64x64: six planes of about 90 KB together; the idle client takes two and stops reading.
  for (std::uint64_t id = 1; id <= 2; ++id) {
    idle->send(snapshot_request(id));
    ASSERT_TRUE(handler.wait_snapshots(1));
    (*handler.take_snapshot())(make_snapshot_frame(64, 64, unsigned(id)));
    ASSERT_TRUE(wait_requests(id));
  }
  std::this_thread::sleep_for(100ms);
  const auto held = server->counters().reply_bytes_held;
  EXPECT_GT(held, 150000u);
  EXPECT_LE(held, 200000u);
  // Another client's snapshot would go over the limit for all: BUSY at once, naming it.
  other.send(snapshot_request(10));
  auto r = other.reply();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->has_error()) << r->DebugString();
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_BUSY);
  EXPECT_NE(r->error().message().find("the limit for all clients is 200000 bytes"), std::string::npos)
      << r->error().message();
  // Status (small) still fits.
  expect_status_works(other, 11);
  // The idle client leaves without reading: its bytes are given back.
  idle.reset();
  EXPECT_TRUE(wait_bytes_held(0)) << server->counters().reply_bytes_held << " bytes still held";
  other.send(snapshot_request(12));
  ASSERT_TRUE(handler.wait_snapshots(1));
  (*handler.take_snapshot())(make_snapshot_frame(64, 64, 12));
  auto parts = other.receive_parts();
  ASSERT_TRUE(parts.has_value());
  ASSERT_TRUE(r->ParseFromArray((*parts)[0].data(), int((*parts)[0].size())));
  EXPECT_TRUE(r->has_snapshot()) << r->DebugString();
}

TEST_F(ControlServerTest, ASnapshotThatExpiresIsAnsweredWithTheHandlersReason) {
  start();
  handler.camera_away = true;
  Client client(ctx, server->endpoint());
  client.send(snapshot_request(81, 150));
  ASSERT_TRUE(handler.wait_snapshots(1));
  const auto t0 = std::chrono::steady_clock::now();
  auto r = client.reply();
  ASSERT_TRUE(r.has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 100ms) << "answered at the deadline, not before";
  ASSERT_TRUE(r->has_error());
  EXPECT_EQ(r->error().code(), v1::ERROR_CODE_UNAVAILABLE);
  EXPECT_NE(r->error().message().find("within 150 ms: the camera is Reopening"), std::string::npos)
      << r->error().message();
}

TEST_F(ControlServerTest, StatusCarriesTheControlCounters) {
  ControlServerOptions options;
  options.reply_limits.global_bytes = 123456789;
  start(options);
  Client client(ctx, server->endpoint());
  client.send(status_request(1));
  ASSERT_TRUE(client.reply().has_value());
  client.send(status_request(2));
  auto r = client.reply();
  ASSERT_TRUE(r.has_value() && r->has_status());
  const auto &c = r->status().control();
  EXPECT_EQ(c.requests(), 2u);
  EXPECT_EQ(c.reply_bytes_limit(), 123456789u);
  EXPECT_EQ(c.client_reply_bytes_limit(), options.reply_limits.client_bytes);
  EXPECT_GT(c.peak_reply_bytes_held(), 0u);
}

TEST_F(ControlServerTest, StartFailuresNameTheEndpoint) {
  start();
  ControlConfig taken;
  taken.endpoint = server->endpoint();
  auto again = ControlServer::start(ctx, taken, handler);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.message().find(server->endpoint()), std::string::npos) << again.message();

  ControlConfig bogus;
  bogus.endpoint = "bogus://x";
  auto b = ControlServer::start(ctx, bogus, handler);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.message().find("bogus://x"), std::string::npos) << b.message();

  ControlConfig zero;
  zero.endpoint = "tcp://127.0.0.1:*";
  zero.max_request_bytes = 0;
  auto z = ControlServer::start(ctx, zero, handler);
  ASSERT_FALSE(z.ok());
  EXPECT_NE(z.message().find("max_request_bytes=0"), std::string::npos) << z.message();
}

} // namespace
