// polarctl against a real polard with CURVE ([security], README "Remote access"), as a user
// runs it: keygen's files, every refusal's message (exit non-zero, never a timeout: each
// command has --timeout 30000 and the refusals must not be the "did not answer" of one),
// the right keys at work (status with SecurityStats, get, set, record over a CURVE stream),
// the --serial and $POLARCTL_CLIENT_KEY defaults, and a key revoked by a reload.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <csignal>
#include <optional>
#include <sys/stat.h>
#include <thread>

#include "child_process.h"
#include "live_daemon.h"
#include "live_daemon_test.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;
using test::CommandResult;

constexpr const char *kTimeout = "30000"; // ms: a refusal must come long before

CommandResult run(std::vector<std::string> args, const std::vector<std::string> &env = {}) {
  args.insert(args.begin(), binary("client/polarctl"));
  if (!env.empty()) { // through env(1): run_command passes this process' environment on
    args.insert(args.begin(), env.begin(), env.end());
    args.insert(args.begin(), "/usr/bin/env");
  }
  return test::run_command(args, 90s);
}

std::string text_of(const std::vector<std::string> &args) {
  std::string s = "polarctl";
  for (const auto &a : args)
    s += " " + a;
  return s;
}

// Runs polarctl `args`; expects `exit_code` and each of `expected` in its output, and no
// sign of a timeout.
CommandResult expect(const std::vector<std::string> &args, int exit_code, const std::vector<std::string> &expected,
                     const std::vector<std::string> &env = {}) {
  CommandResult r = run(args, env);
  EXPECT_FALSE(r.timed_out) << text_of(args);
  EXPECT_EQ(r.exit_code, exit_code) << text_of(args) << ":\n" << r.out;
  for (const auto &text : expected)
    EXPECT_NE(r.out.find(text), std::string::npos) << text_of(args) << ": no '" << text << "' in:\n" << r.out;
  for (const char *timeout_sign : {"did not answer within", "no answer from polard", "within 30000 ms"})
    EXPECT_EQ(r.out.find(timeout_sign), std::string::npos) << text_of(args) << ": a timeout, not a refusal:\n" << r.out;
  return r;
}

unsigned mode_of(const fs::path &path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? unsigned(st.st_mode & 07777) : 0u;
}

// The public key polarctl keygen printed ("public key  <40 chars>").
std::string public_key_in(const std::string &keygen_output) {
  const std::string label = "public key  ";
  const auto at = keygen_output.find(label);
  return at == std::string::npos ? std::string() : keygen_output.substr(at + label.size(), 40);
}

class PolarctlRemoteAccessTest : public test::LiveDaemonTest {
protected:
  PolarctlRemoteAccessTest() : LiveDaemonTest("polarctl-remote-test") {}

  // polarctl keygen PREFIX --role ROLE --name NAME; returns the public key.
  std::string keygen(const std::string &name, const std::string &role) {
    const fs::path prefix = dir_ / "keys" / name;
    auto r = expect({"keygen", prefix.string(), "--role", role, "--name", name}, 0, {"public key  "});
    const std::string key = public_key_in(r.out);
    EXPECT_EQ(key.size(), 40u) << r.out;
    // The line to paste: "ROLE  KEY   NAME".
    EXPECT_NE(r.out.find(key + "   " + name), std::string::npos) << r.out;
    return key;
  }
  std::string secret(const std::string &name) const { return (dir_ / "keys" / (name + ".key_secret")).string(); }
  std::string public_file(const std::string &name) const { return (dir_ / "keys" / (name + ".key")).string(); }

  void write_authorized_keys(const std::vector<std::pair<std::string, std::string>> &role_and_key_of_name) {
    std::ofstream out(authorized_keys_);
    out << "# role  key  name\n";
    for (const auto &[name, role_key] : role_and_key_of_name)
      out << role_key << "   " << name << "\n";
  }

  // Camera and polard with CURVE; fills control_.
  void start(const std::string &serial) {
    ASSERT_NO_FATAL_FAILURE(start_camera(serial));
    const std::string config = write_config(serial,
                                            "[security]\nserver_secret_key = " + secret("server") +
                                                "\nauthorized_keys = " + authorized_keys_.string() + "\n",
                                            "intensity,aolp,dolp,raw");
    test::DaemonEndpoints endpoints;
    std::string error;
    daemon_ = test::start_polard(config, endpoints, error);
    ASSERT_TRUE(daemon_) << error;
    ASSERT_TRUE(daemon_->wait_for_output("streaming", 30s)) << daemon_->output();
    control_ = endpoints.control;
  }

  std::vector<std::string> with_keys(std::vector<std::string> args, const std::string &server,
                                     const std::string &client) const {
    args.insert(args.end(), {"--endpoint", control_, "--timeout", kTimeout, "--server-key", server, "--client-key",
                             client});
    return args;
  }

  fs::path authorized_keys_;
  std::string control_;
};

TEST_F(PolarctlRemoteAccessTest, KeygenWritesBothFilesWithTheirModesAndNeverReplacesThem) {
  const fs::path prefix = dir_ / "new" / "dir" / "alice"; // the folders are created
  auto first = expect({"keygen", prefix.string(), "--name", "alice-laptop"}, 0,
                      {"alice.key (public, mode 644)", "alice.key_secret (secret, mode 600)", "alice-laptop"});
  EXPECT_EQ(mode_of(prefix.string() + ".key"), 0644u);
  EXPECT_EQ(mode_of(prefix.string() + ".key_secret"), 0600u);
  const std::string key = public_key_in(first.out);
  ASSERT_EQ(key.size(), 40u) << first.out;
  EXPECT_NE(first.out.find("read        " + key + "   alice-laptop"), std::string::npos) << first.out;

  expect({"keygen", prefix.string()}, 1, {"exists already", "--force"});
  std::ifstream in(prefix.string() + ".key");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find(key), std::string::npos) << "the refused keygen replaced the key:\n" << text;

  auto forced = expect({"keygen", prefix.string(), "--force", "--role", "control"}, 0, {"control     "});
  EXPECT_NE(public_key_in(forced.out), key);
  EXPECT_EQ(mode_of(prefix.string() + ".key_secret"), 0600u);

  expect({"keygen", prefix.string() + ".key_secret"}, 2, {"without it"});
  expect({"keygen", (dir_ / "x").string(), "--role", "admin"}, 2, {"--role 'admin'", "subscribe, read, control"});
  expect({"keygen", (dir_ / "x").string(), "--name", "has space"}, 2, {"--name 'has space'", "[A-Za-z0-9._@-]"});
}

TEST_F(PolarctlRemoteAccessTest, EveryRefusalSaysWhyAndTheRightKeysWork) {
  authorized_keys_ = dir_ / "authorized_keys";
  keygen("server", "read");
  const std::string alice = keygen("alice", "read"), viewer = keygen("viewer", "subscribe"),
                    lab = keygen("lab", "control");
  keygen("stranger", "read");
  write_authorized_keys({{"alice", "read " + alice}, {"viewer", "subscribe " + viewer}, {"lab", "control " + lab}});
  const std::string serial = test::unique_serial("RA", "A");
  ASSERT_NO_FATAL_FAILURE(start(serial));
  const std::string server = public_file("server");

  // No key at all.
  expect({"status", "--endpoint", control_, "--timeout", kTimeout}, 1,
         {"polarctl status: polard at " + control_ +
          " requires a CURVE key: pass --server-key and --client-key (README, 'Remote access')"});
  // A key polard does not know.
  expect(with_keys({"status"}, server, secret("stranger")), 1,
         {"polard at " + control_ + " did not accept this key (public key ", "stranger.key_secret is not among its "
                                                                              "authorised keys)"});
  // The wrong server key (another client's public key instead of polard's).
  expect(with_keys({"status"}, public_file("lab"), secret("alice")), 1,
         {"polard at " + control_ + " broke off the CURVE handshake: the server key " + public_file("lab")});
  // A client's own public key as the server key.
  expect(with_keys({"status"}, public_file("alice"), secret("alice")), 2, {"the same public key as"});
  // Known keys whose role is not enough: polard's PERMISSION_DENIED.
  const fs::path snap = dir_ / "snap";
  expect(with_keys({"snapshot", "-o", snap.string()}, server, secret("viewer")), 1,
         {"polarctl snapshot: polard at " + control_ + " did not accept this key (role read needed for snapshot",
          "'viewer'", "subscribe"});
  EXPECT_FALSE(fs::exists(snap));
  expect(with_keys({"set", "ExposureTime", "5000"}, server, secret("alice")), 1,
         {"did not accept this key (role control needed for ", "'alice'"});
  expect(with_keys({"reload"}, server, secret("alice")), 1, {"did not accept this key (role control needed for "});
  // A secret key others can read is refused before any connection.
  const fs::path loose = dir_ / "loose.key_secret";
  fs::copy_file(secret("alice"), loose);
  ::chmod(loose.c_str(), 0644);
  expect(with_keys({"status"}, server, loose.string()), 2, {"chmod 600"});
  // --client-key without a server key, and a server key without a client key anywhere.
  expect({"status", "--endpoint", control_, "--client-key", secret("alice")}, 2, {"--client-key needs --server-key"});
  expect({"status", "--endpoint", control_, "--server-key", server}, 2, {"no client key was given"},
         {"HOME=" + (dir_ / "empty-home").string(), "POLARCTL_CLIENT_KEY="});
  EXPECT_TRUE(daemon_->running()) << daemon_->output();

  // The right keys.
  auto status = expect(with_keys({"status"}, server, secret("alice")), 0, {"state       STREAMING"});
  // The stranger's handshake was refused on the control socket by ZAP; the NULL client's and
  // the wrong server key's never reach ZAP, the socket monitor counts them; the
  // snapshot/set/reload refusals were requests.
  const std::string refused = "security    curve, 3 authorised keys; refused: 0 subscribe and ";
  const auto at = status.out.find(refused);
  ASSERT_NE(at, std::string::npos) << status.out;
  EXPECT_GE(std::stoi(status.out.substr(at + refused.size())), 1) << status.out;
  const std::string handshakes = " control handshakes, ";
  const auto failed_at = status.out.find(handshakes, at);
  ASSERT_NE(failed_at, std::string::npos) << status.out;
  EXPECT_GE(std::stoi(status.out.substr(failed_at + handshakes.size())), 1) << "the NULL client was not counted";
  EXPECT_NE(status.out.find(" without a key, 3 requests for their key's role"), std::string::npos) << status.out;
  expect(with_keys({"get", "ExposureTime"}, server, secret("alice")), 0, {"ExposureTime = "});
  expect(with_keys({"set", "ExposureTime", "5000"}, server, secret("lab")), 0, {"ExposureTime = 5000 us"});
  const fs::path rec = dir_ / "rec";
  expect(with_keys({"record", "-o", rec.string(), "--frames", "2"}, server, secret("alice")), 0,
         {"recorded 2 frame(s) of " + serial + "/polar"});
  expect(with_keys({"monitor", "--count", "1"}, server, secret("alice")), 0, {" fps in "});

  // --serial: the server key is the public file next to the config's server_secret_key, the
  // client key $POLARCTL_CLIENT_KEY, or ~/.config/polarctl/client.key_secret.
  const fs::path config_dir = dir_ / "client-config";
  fs::create_directories(config_dir);
  std::ofstream(config_dir / (serial + ".conf"))
      << "[camera]\nserial = " << serial << "\n[control]\nendpoint = " << control_
      << "\n[security]\nserver_secret_key = " << secret("server") << "\nauthorized_keys = " << authorized_keys_.string()
      << "\n";
  const std::vector<std::string> by_serial = {"status", "--serial", serial, "--config-dir", config_dir.string(),
                                              "--timeout", kTimeout};
  expect(by_serial, 0, {"security    curve"}, {"POLARCTL_CLIENT_KEY=" + secret("alice")});
  const fs::path home = dir_ / "home";
  fs::create_directories(home / ".config" / "polarctl");
  fs::copy_file(secret("lab"), home / ".config" / "polarctl" / "client.key_secret");
  expect(by_serial, 0, {"security    curve"}, {"HOME=" + home.string(), "POLARCTL_CLIENT_KEY="});
  expect(by_serial, 2, {"no client key was given", "polarctl keygen"},
         {"HOME=" + (dir_ / "empty-home").string(), "POLARCTL_CLIENT_KEY="});
}

TEST_F(PolarctlRemoteAccessTest, AKeyRemovedAndReloadedLosesAccessWithoutARestart) {
  authorized_keys_ = dir_ / "authorized_keys";
  keygen("server", "read");
  const std::string alice = keygen("alice", "read"), lab = keygen("lab", "control");
  write_authorized_keys({{"alice", "read " + alice}, {"lab", "control " + lab}});
  ASSERT_NO_FATAL_FAILURE(start(test::unique_serial("RA", "R")));
  const std::string server = public_file("server");
  expect(with_keys({"status"}, server, secret("alice")), 0, {"security    curve, 2 authorised keys"});

  // alice records meanwhile; status names her among the subscribers.
  const fs::path rec = dir_ / "rec";
  test::ChildProcess recording({binary("client/polarctl"), "record", "-o", rec.string(), "--frames", "100000",
                                "--endpoint", control_, "--timeout", kTimeout, "--server-key", server, "--client-key",
                                secret("alice")});
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (!fs::exists(rec / "frame000002") && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(fs::exists(rec / "frame000002")) << recording.output();
  expect(with_keys({"status"}, server, secret("lab")), 0, {"subscriber  alice (read) from 127.0.0.1"});

  write_authorized_keys({{"lab", "control " + lab}});
  expect(with_keys({"reload"}, server, secret("lab")), 0, {"reloaded"});
  expect(with_keys({"status"}, server, secret("alice")), 1, {"did not accept this key (public key "});
  auto status = expect(with_keys({"status"}, server, secret("lab")), 0, {"security    curve, 1 authorised key;"});
  // Her subscription is cut off and its reconnect refused: record says so and stops.
  EXPECT_TRUE(recording.wait_for_output("did not accept this key (public key ", 30s)) << recording.output();
  EXPECT_EQ(recording.stop(SIGTERM, 10s), std::optional<int>(1)) << recording.output();
  EXPECT_EQ(recording.output().find("within 30000 ms"), std::string::npos) << recording.output();
  EXPECT_EQ(recording.output().find("stopped by a signal"), std::string::npos) << "record did not stop by itself:\n"
                                                                               << recording.output();
  std::printf("polarctl record after its key was revoked:\n%s", recording.output().c_str());
  EXPECT_TRUE(daemon_->running()) << daemon_->output();
}

} // namespace
} // namespace polar
