// Issue 15: polard with CURVE on both sockets and roles per key (proto/README.md §5), as it
// runs in the field: polar-fake-camera on loopback, polard started on a config with
// [security], and raw cppzmq clients here with their own CURVE keys (zmq_curve_keypair),
// whose files are written in the documented zcert format. Every refusal is checked for its
// documented message and its count in status; a key removed and reloaded loses access
// without a restart while a subscriber with another key keeps its stream without a gap;
// and the non-loopback rule and allow_insecure_remote are checked at start.
#include <array>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <sys/stat.h>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "child_process.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "zmq_receive.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;

struct Keys {
  std::string public_z85, secret_z85;
};

Keys make_keys() {
  char pub[41] = {}, sec[41] = {};
  EXPECT_EQ(zmq_curve_keypair(pub, sec), 0) << "libzmq without CURVE";
  return {pub, sec};
}

// CZMQ's zcert text, as docs and pyzmq's zmq.auth write it.
std::string certificate(const Keys &k, bool with_secret) {
  std::string text = std::string("#   ZeroMQ CURVE ") + (with_secret ? "**Secret** " : "") + "Certificate\n\n" +
                     "metadata\ncurve\n    public-key = \"" + k.public_z85 + "\"\n";
  if (with_secret)
    text += "    secret-key = \"" + k.secret_z85 + "\"\n";
  return text;
}

class RemoteAccessTest : public test::LiveDaemonTest {
protected:
  RemoteAccessTest() : LiveDaemonTest("polard-remote-access") {}

  void SetUp() override {
    LiveDaemonTest::SetUp();
    server_ = make_keys();
    const fs::path secret = dir_ / "server.key_secret";
    std::ofstream(secret) << certificate(server_, true);
    fs::permissions(secret, fs::perms::owner_read | fs::perms::owner_write);
    std::ofstream(dir_ / "server.key") << certificate(server_, false);
    for (const char *name : {"lab-script", "alice-laptop", "workstation-3", "viewer-2", "stranger"})
      keys_[name] = make_keys();
  }

  // The authorised keys file: one line per (role, name); "stranger" is never listed.
  void write_authorized_keys(const std::vector<std::pair<std::string, std::string>> &entries,
                             const std::string &garbage = "") {
    std::ofstream out(dir_ / "authorized_keys");
    out << "# role       public key                                  name\n";
    for (const auto &[role, name] : entries)
      out << role << "  " << keys_.at(name).public_z85 << "  " << name << "\n";
    out << garbage;
  }

  std::string security_config() const {
    return "[security]\nserver_secret_key = " + (dir_ / "server.key_secret").string() +
           "\nauthorized_keys = " + (dir_ / "authorized_keys").string() + "\n";
  }

  test::DaemonEndpoints start_daemon(const std::string &config) {
    test::DaemonEndpoints endpoints;
    std::string error;
    daemon_ = test::start_polard(config, endpoints, error);
    EXPECT_TRUE(daemon_) << error;
    return endpoints;
  }

  // A CURVE client socket for `name`'s key (none: the NULL mechanism).
  zmq::socket_t client(zmq::socket_type type, const std::optional<std::string> &name) {
    zmq::socket_t s(context_, type);
    s.set(zmq::sockopt::linger, 0);
    if (name) {
      s.set(zmq::sockopt::curve_serverkey, server_.public_z85);
      s.set(zmq::sockopt::curve_publickey, keys_.at(*name).public_z85);
      s.set(zmq::sockopt::curve_secretkey, keys_.at(*name).secret_z85);
    }
    return s;
  }

  zmq::socket_t dealer(const std::string &endpoint, const std::optional<std::string> &name) {
    zmq::socket_t s = client(zmq::socket_type::dealer, name);
    s.connect(endpoint);
    return s;
  }

  zmq::socket_t subscriber(const std::string &endpoint, const std::optional<std::string> &name) {
    zmq::socket_t s = client(zmq::socket_type::sub, name);
    s.set(zmq::sockopt::rcvhwm, 10000); // frames wait here while the test does other things
    s.set(zmq::sockopt::subscribe, serial_ + "/polar");
    s.connect(endpoint);
    return s;
  }

  // The Reply to `request` on `socket`, or nullopt when none came within `timeout` (a
  // refused handshake: libzmq never delivers the request).
  std::optional<v1::Reply> ask(zmq::socket_t &socket, const v1::Request &request,
                               std::chrono::milliseconds timeout = 10s) {
    std::string bytes;
    request.SerializeToString(&bytes);
    std::array<zmq::const_buffer, 2> parts = {zmq::buffer(std::string_view()), zmq::buffer(bytes)};
    if (!zmq::send_multipart(socket, parts, zmq::send_flags::dontwait))
      return std::nullopt;
    auto reply = test::receive(socket, timeout);
    if (!reply || reply->size() < 2)
      return std::nullopt;
    v1::Reply r;
    if (!r.ParseFromArray((*reply)[1].data(), int((*reply)[1].size())))
      return std::nullopt;
    return r;
  }

  static v1::Request status_request() {
    v1::Request r;
    r.set_request_id(1);
    r.mutable_status();
    return r;
  }

  // Status as `name` sees it (a read or control key).
  v1::StatusReply status(const std::string &endpoint, const std::string &name) {
    zmq::socket_t s = dealer(endpoint, name);
    auto r = ask(s, status_request());
    EXPECT_TRUE(r && r->has_status()) << (r ? r->DebugString() : "no reply") << daemon_->output();
    return r && r->has_status() ? r->status() : v1::StatusReply();
  }

  // Waits until status lists a subscriber with key `name`.
  bool wait_for_subscriber(const std::string &endpoint, const std::string &name) {
    for (auto until = std::chrono::steady_clock::now() + 10s; std::chrono::steady_clock::now() < until;) {
      const v1::StatusReply now = status(endpoint, "lab-script");
      for (const auto &s : now.security().subscribers())
        if (s.key_name() == name)
          return true;
      std::this_thread::sleep_for(100ms);
    }
    return false;
  }

  void expect_denied(const std::optional<v1::Reply> &r, const std::string &message) {
    ASSERT_TRUE(r.has_value()) << "no reply";
    ASSERT_TRUE(r->has_error()) << r->DebugString();
    EXPECT_EQ(r->error().code(), v1::ERROR_CODE_PERMISSION_DENIED);
    EXPECT_EQ(r->error().field(), "role");
    EXPECT_EQ(r->error().message(), message);
  }

  std::string start_curve_daemon(test::DaemonEndpoints &ep, const std::string &planes = "intensity") {
    serial_ = test::unique_serial("PR", "C");
    start_camera(serial_);
    const std::string config = write_config(serial_, security_config(), planes);
    ep = start_daemon(config);
    return config;
  }

  Keys server_;
  std::map<std::string, Keys> keys_;
  std::string serial_;
  zmq::context_t context_{1};
};

std::optional<v1::FrameHeader> next_frame(zmq::socket_t &sub, std::chrono::milliseconds timeout) {
  auto parts = test::receive(sub, timeout);
  v1::FrameHeader h;
  if (!parts || parts->size() < 2 || !h.ParseFromArray((*parts)[1].data(), int((*parts)[1].size())))
    return std::nullopt;
  return h;
}

TEST_F(RemoteAccessTest, EveryKeyGetsWhatItsRoleAllowsAndRefusalsAreCounted) {
  write_authorized_keys({{"control", "lab-script"}, {"read", "alice-laptop"}, {"subscribe", "workstation-3"}});
  test::DaemonEndpoints ep;
  start_curve_daemon(ep);
  ASSERT_FALSE(ep.control.empty());
  EXPECT_TRUE(daemon_->wait_for_output("(CURVE, 3 authorised keys)", 5s)) << daemon_->output();

  // No key at all (NULL mechanism against a CURVE server) and a key not listed: the
  // handshake fails, so no request is ever delivered.
  {
    zmq::socket_t none = dealer(ep.control, std::nullopt);
    EXPECT_FALSE(ask(none, status_request(), 1500ms).has_value()) << "a client without a key was answered";
    zmq::socket_t stranger = dealer(ep.control, "stranger");
    EXPECT_FALSE(ask(stranger, status_request(), 1500ms).has_value()) << "an unknown key was answered";
    zmq::socket_t stranger_sub = subscriber(ep.publish, "stranger");
    EXPECT_FALSE(next_frame(stranger_sub, 1500ms).has_value()) << "an unknown key received frames";
  }

  // subscribe: the stream, no request.
  zmq::socket_t sub = subscriber(ep.publish, "workstation-3");
  ASSERT_TRUE(next_frame(sub, 10s).has_value()) << daemon_->output();
  zmq::socket_t subscribe_key = dealer(ep.control, "workstation-3");
  expect_denied(ask(subscribe_key, status_request()), "role read needed for status; key 'workstation-3' has role subscribe");
  v1::Request snapshot;
  snapshot.set_request_id(2);
  snapshot.mutable_snapshot()->set_timeout_ms(5000);
  expect_denied(ask(subscribe_key, snapshot), "role read needed for snapshot; key 'workstation-3' has role subscribe");

  // read: status, snapshot, get_feature; not set_feature or reload_config.
  zmq::socket_t read_key = dealer(ep.control, "alice-laptop");
  auto st = ask(read_key, status_request());
  ASSERT_TRUE(st && st->has_status()) << (st ? st->DebugString() : "no reply");
  auto snap = ask(read_key, snapshot);
  ASSERT_TRUE(snap && snap->has_snapshot()) << (snap ? snap->DebugString() : "no reply");
  v1::Request get;
  get.set_request_id(3);
  get.mutable_get_feature()->add_names("ExposureTime");
  auto got = ask(read_key, get);
  ASSERT_TRUE(got && got->has_get_feature()) << (got ? got->DebugString() : "no reply");
  v1::Request set;
  set.set_request_id(4);
  set.mutable_set_feature()->set_name("ExposureTime");
  set.mutable_set_feature()->mutable_value()->set_float_value(5000.0);
  expect_denied(ask(read_key, set), "role control needed for set_feature; key 'alice-laptop' has role read");
  v1::Request reload;
  reload.set_request_id(5);
  reload.mutable_reload_config()->set_dry_run(true);
  expect_denied(ask(read_key, reload), "role control needed for reload_config; key 'alice-laptop' has role read");

  // control: everything.
  zmq::socket_t control_key = dealer(ep.control, "lab-script");
  auto set_reply = ask(control_key, set);
  ASSERT_TRUE(set_reply && set_reply->has_set_feature()) << (set_reply ? set_reply->DebugString() : "no reply");
  auto reload_reply = ask(control_key, reload);
  ASSERT_TRUE(reload_reply && reload_reply->has_reload_config())
      << (reload_reply ? reload_reply->DebugString() : "no reply");

  ASSERT_TRUE(wait_for_subscriber(ep.control, "workstation-3")) << daemon_->output();
  const auto sec = status(ep.control, "lab-script").security();
  EXPECT_EQ(sec.mechanism(), "curve");
  EXPECT_FALSE(sec.insecure_remote());
  EXPECT_EQ(sec.authorized_keys(), 3u);
  EXPECT_EQ(sec.requests_denied(), 4u);
  EXPECT_GE(sec.control_denied(), 1u); // the stranger's DEALER retries: each attempt counts
  EXPECT_GE(sec.subscribe_denied(), 1u);
  EXPECT_GE(sec.handshakes_failed(), 1u) << "the client without a key was not counted";
  bool listed = false;
  for (const auto &s : sec.subscribers())
    if (s.key_name() == "workstation-3") {
      listed = true;
      EXPECT_EQ(s.role(), "subscribe");
      EXPECT_EQ(s.peer_address().rfind("127.0.0.1:", 0), 0u) << s.peer_address();
    }
  EXPECT_TRUE(listed) << sec.DebugString();
  // The request denials are logged (once per key and minute), naming the key.
  EXPECT_TRUE(daemon_->wait_for_output("alice-laptop", 5s)) << daemon_->output();
}

TEST_F(RemoteAccessTest, ARemovedKeyLosesAccessAtReloadAndOtherSubscribersKeepTheirStream) {
  write_authorized_keys({{"control", "lab-script"}, {"read", "alice-laptop"}, {"subscribe", "viewer-2"}});
  test::DaemonEndpoints ep;
  start_curve_daemon(ep);
  ASSERT_FALSE(ep.control.empty());

  // One subscriber at a time, so that the daemon pairs each connection with its key.
  zmq::socket_t staying = subscriber(ep.publish, "viewer-2");
  auto first = next_frame(staying, 10s);
  ASSERT_TRUE(first.has_value()) << daemon_->output();
  ASSERT_TRUE(wait_for_subscriber(ep.control, "viewer-2")) << daemon_->output();
  zmq::socket_t leaving = subscriber(ep.publish, "alice-laptop");
  ASSERT_TRUE(wait_for_subscriber(ep.control, "alice-laptop")) << daemon_->output();
  // Streaming to her right up to the reload: five frames in a row first.
  std::uint64_t last_before_reload = 0;
  for (int n = 0; n < 5; ++n) {
    auto h = next_frame(leaving, 10s);
    ASSERT_TRUE(h.has_value()) << daemon_->output();
    last_before_reload = h->sequence();
  }
  zmq::socket_t alice = dealer(ep.control, "alice-laptop");
  auto before = ask(alice, status_request());
  ASSERT_TRUE(before && before->has_status());
  const std::uint64_t subscribe_denied_before = before->status().security().subscribe_denied();

  // alice-laptop goes; a reload (no restart) takes it out.
  write_authorized_keys({{"control", "lab-script"}, {"subscribe", "viewer-2"}});
  zmq::socket_t lab = dealer(ep.control, "lab-script");
  v1::Request reload;
  reload.set_request_id(9);
  reload.mutable_reload_config();
  auto reloaded = ask(lab, reload);
  ASSERT_TRUE(reloaded && reloaded->has_reload_config()) << (reloaded ? reloaded->DebugString() : "no reply");
  EXPECT_TRUE(reloaded->reload_config().applied());

  // What had been published when the reload was answered: the cut-off is part of the reload.
  auto after_reload = ask(lab, status_request());
  ASSERT_TRUE(after_reload && after_reload->has_status());
  const std::uint64_t published_at_reload = after_reload->status().frames_published();

  // Her open control connection is refused at its next request...
  const std::string prefix = keys_.at("alice-laptop").public_z85.substr(0, 8);
  expect_denied(ask(alice, status_request()), "role read needed for status; key " + prefix + "\u2026 is no longer authorised");
  // ...and her subscription is cut off: what was queued drains, then nothing more comes
  // (at 10 fps, a subscriber still connected would never be quiet for 1.5 s).
  const auto cut_deadline = std::chrono::steady_clock::now() + 10s;
  bool quiet = false;
  std::uint64_t last_to_leaving = 0;
  while (!quiet && std::chrono::steady_clock::now() < cut_deadline) {
    auto h = next_frame(leaving, 1500ms);
    quiet = !h.has_value();
    if (h)
      last_to_leaving = std::max(last_to_leaving, h->sequence());
  }
  EXPECT_TRUE(quiet) << "the removed key's subscriber still receives frames\n" << daemon_->output();
  // Frames already in the sockets' buffers when the connection was shut down may still
  // arrive; frames published later may not.
  std::cout << "removed key: last frame before the reload " << last_before_reload << ", frames published when the "
            << "reload was answered " << published_at_reload << ", last frame received after it "
            << (last_to_leaving ? std::to_string(last_to_leaving) : std::string("none")) << "\n";
  EXPECT_LE(last_to_leaving, published_at_reload + 1) << "the removed key kept receiving after the reload";

  // The other subscriber received every frame, before, during and after the reload.
  std::uint64_t last = first->sequence();
  for (int n = 0; n < 20; ++n) {
    auto h = next_frame(staying, 10s);
    ASSERT_TRUE(h.has_value()) << "viewer-2's stream stopped after " << n << " frames\n" << daemon_->output();
    ASSERT_EQ(h->sequence(), last + 1) << "gap in viewer-2's stream";
    last = h->sequence();
  }

  const auto sec = status(ep.control, "lab-script").security();
  EXPECT_EQ(sec.authorized_keys(), 2u);
  EXPECT_GT(sec.subscribe_denied(), subscribe_denied_before) << "the cut-off subscriber's reconnect was not refused";
  EXPECT_GE(sec.requests_denied(), 1u);
  for (const auto &s : sec.subscribers())
    EXPECT_NE(s.key_name(), "alice-laptop") << sec.DebugString();
  EXPECT_TRUE(daemon_->wait_for_output("removed alice-laptop", 5s)) << daemon_->output();
}

TEST_F(RemoteAccessTest, ABadAuthorisedKeysFileRefusesTheReloadAndTheTableStays) {
  write_authorized_keys({{"control", "lab-script"}, {"read", "alice-laptop"}});
  test::DaemonEndpoints ep;
  start_curve_daemon(ep);
  ASSERT_FALSE(ep.control.empty());

  write_authorized_keys({{"control", "lab-script"}}, "admin  not-a-key  mallory\n");
  zmq::socket_t lab = dealer(ep.control, "lab-script");
  v1::Request reload;
  reload.set_request_id(9);
  reload.mutable_reload_config();
  auto refused = ask(lab, reload);
  ASSERT_TRUE(refused && refused->has_error()) << (refused ? refused->DebugString() : "no reply");
  EXPECT_EQ(refused->error().code(), v1::ERROR_CODE_INVALID_VALUE);
  const std::string file = (dir_ / "authorized_keys").string();
  EXPECT_NE(refused->error().message().find(file + ":3"), std::string::npos) << refused->error().message();
  EXPECT_NE(refused->error().message().find("running config is kept"), std::string::npos) << refused->error().message();

  // alice-laptop, in the table still running, keeps her access.
  zmq::socket_t alice = dealer(ep.control, "alice-laptop");
  auto st = ask(alice, status_request());
  ASSERT_TRUE(st && st->has_status()) << (st ? st->DebugString() : "no reply");
  EXPECT_EQ(st->status().security().authorized_keys(), 2u);

  // A world-writable file is refused the same way (anyone could add a key).
  write_authorized_keys({{"control", "lab-script"}});
  fs::permissions(file, fs::perms::others_write, fs::perm_options::add);
  auto writable = ask(lab, reload);
  ASSERT_TRUE(writable && writable->has_error()) << (writable ? writable->DebugString() : "no reply");
  EXPECT_NE(writable->error().message().find(file), std::string::npos) << writable->error().message();
  auto still = ask(alice, status_request());
  EXPECT_TRUE(still && still->has_status()) << (still ? still->DebugString() : "no reply");
}

TEST_F(RemoteAccessTest, ANonLoopbackEndpointWithoutCurveIsRefusedAtStartAndByCheckConfig) {
  const fs::path config = dir_ / "open.conf";
  std::ofstream(config) << "[camera]\nserial = OPEN1\n[publish]\nendpoint = tcp://*:*\n[control]\n"
                           "endpoint = tcp://127.0.0.1:*\n";
  for (bool check : {true, false}) {
    std::vector<std::string> argv = {binary("daemon/polard")};
    if (check)
      argv.push_back("--check-config");
    argv.insert(argv.end(), {"--config", config.string()});
    auto r = test::run_command(argv, 30s);
    EXPECT_FALSE(r.timed_out);
    EXPECT_NE(r.exit_code, 0) << r.out;
    for (const char *expected : {"[publish] endpoint=tcp://*:* can be reached from other machines",
                                 "server_secret_key is not set", "allow_insecure_remote = true"})
      EXPECT_NE(r.out.find(expected), std::string::npos)
          << (check ? "--check-config" : "start") << ": expected '" << expected << "' in:\n" << r.out;
  }
}

TEST_F(RemoteAccessTest, AllowInsecureRemoteServesWithAWarningThatStatusShows) {
  serial_ = test::unique_serial("PR", "I");
  start_camera(serial_);
  std::string config = write_config(serial_, "[security]\nallow_insecure_remote = true\n", "intensity");
  {
    // Publish on every interface instead of loopback.
    std::ifstream in(config);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string loopback = "[publish]\nendpoint = tcp://127.0.0.1:*";
    const auto at = text.find(loopback);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, loopback.size(), "[publish]\nendpoint = tcp://*:*");
    std::ofstream(config) << text;
  }
  const auto ep = start_daemon(config);
  ASSERT_FALSE(ep.control.empty());
  const std::string out = daemon_->output();
  EXPECT_NE(out.find("serving [publish] endpoint=tcp://*:* without authentication"), std::string::npos) << out;

  zmq::socket_t sub = subscriber("tcp://127.0.0.1:" + ep.publish.substr(ep.publish.rfind(':') + 1), std::nullopt);
  ASSERT_TRUE(next_frame(sub, 10s).has_value()) << daemon_->output();
  zmq::socket_t control = dealer(ep.control, std::nullopt);
  auto st = ask(control, status_request());
  ASSERT_TRUE(st && st->has_status()) << (st ? st->DebugString() : "no reply");
  const auto &sec = st->status().security();
  EXPECT_EQ(sec.mechanism(), "null");
  EXPECT_TRUE(sec.insecure_remote());
  EXPECT_EQ(sec.authorized_keys(), 0u);
  EXPECT_EQ(sec.subscribers_size(), 1) << sec.DebugString();
}

} // namespace
} // namespace polar
