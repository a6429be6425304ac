// Issue 18: polard's HTTP endpoint ([http]; docs/web.md) as it runs in the field:
// polar-fake-camera on loopback, polard with [http] on an ephemeral port, and libsoup's
// own client (SoupSession) here, over real sockets: /healthz follows the camera, /metrics
// has its content type, every refusal has its status and its count in StatusReply.http,
// the token is required by header or query, HTTPS serves a certificate made here (openssl
// CLI), and the non-loopback rule refuses at start naming the key.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <zmq.hpp>

#include <arpa/inet.h>
#include <libsoup/soup.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "child_process.h"
#include "control_request.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;

struct GObjectUnref {
  void operator()(gpointer p) const {
    if (p)
      g_object_unref(p);
  }
};
template <typename T> using GObjectPtr = std::unique_ptr<T, GObjectUnref>;

struct HttpReply {
  guint status = 0;
  std::string content_type, body, error;
  std::map<std::string, std::string> headers; // the response headers asked for
};

struct HttpRequest {
  std::string method = "GET";
  std::map<std::string, std::string> headers;
  std::string body;                // sent when not empty
  std::string trusted_certificate; // a PEM file: the one certificate accepted over https
  std::vector<std::string> want_headers;

  HttpRequest &with_method(std::string m) { return method = std::move(m), *this; }
  HttpRequest &with_header(const std::string &name, std::string value) { return headers[name] = std::move(value), *this; }
  HttpRequest &with_body(std::string b) { return body = std::move(b), *this; }
  HttpRequest &trusting(std::string file) { return trusted_certificate = std::move(file), *this; }
  HttpRequest &want(std::string name) { return want_headers.push_back(std::move(name)), *this; }
};

HttpRequest bearer(const std::string &token) { return HttpRequest().with_header("Authorization", "Bearer " + token); }

// One request with a fresh SoupSession (no connection reused between requests).
HttpReply http(const std::string &url, const HttpRequest &request = {}) {
  HttpReply reply;
  GObjectPtr<SoupSession> session(soup_session_new());
  soup_session_set_timeout(session.get(), 10);
  GObjectPtr<SoupMessage> message(soup_message_new(request.method.c_str(), url.c_str()));
  if (!message) {
    reply.error = "bad URL " + url;
    return reply;
  }
  for (const auto &[name, value] : request.headers)
    soup_message_headers_replace(soup_message_get_request_headers(message.get()), name.c_str(), value.c_str());
  if (!request.body.empty()) {
    GBytes *bytes = g_bytes_new(request.body.data(), request.body.size());
    soup_message_set_request_body_from_bytes(message.get(), "text/plain", bytes);
    g_bytes_unref(bytes);
  }
  GObjectPtr<GTlsCertificate> trusted;
  if (!request.trusted_certificate.empty()) {
    GError *error = nullptr;
    trusted.reset(g_tls_certificate_new_from_file(request.trusted_certificate.c_str(), &error));
    if (!trusted) {
      reply.error = error ? error->message : "cannot load the certificate";
      g_clear_error(&error);
      return reply;
    }
    g_signal_connect(message.get(), "accept-certificate",
                     G_CALLBACK(+[](SoupMessage *, GTlsCertificate *peer, GTlsCertificateFlags, gpointer expected) {
                       return gboolean(g_tls_certificate_is_same(peer, static_cast<GTlsCertificate *>(expected)));
                     }),
                     trusted.get());
  }
  GError *error = nullptr;
  GBytes *body = soup_session_send_and_read(session.get(), message.get(), nullptr, &error);
  if (!body) {
    reply.error = error ? error->message : "no reply";
    g_clear_error(&error);
    return reply;
  }
  gsize size = 0;
  const auto *data = static_cast<const char *>(g_bytes_get_data(body, &size));
  reply.body.assign(data ? data : "", size);
  g_bytes_unref(body);
  reply.status = soup_message_get_status(message.get());
  SoupMessageHeaders *headers = soup_message_get_response_headers(message.get());
  if (const char *type = soup_message_headers_get_one(headers, "Content-Type"))
    reply.content_type = type;
  for (const auto &name : request.want_headers)
    if (const char *value = soup_message_headers_get_one(headers, name.c_str()))
      reply.headers[name] = value;
  return reply;
}

std::string describe(const HttpReply &r) {
  return "status " + std::to_string(r.status) + (r.error.empty() ? "" : " error '" + r.error + "'") + " body '" +
         r.body + "'";
}

class WebServerTest : public test::LiveDaemonTest {
protected:
  WebServerTest() : LiveDaemonTest("polard-web") {}


  // Polls `url` until it answers `status` (at most `timeout`); the last reply.
  HttpReply wait_for(const std::string &url, guint status, std::chrono::seconds timeout,
                     const HttpRequest &request = {}) {
    HttpReply r;
    for (auto deadline = std::chrono::steady_clock::now() + timeout; std::chrono::steady_clock::now() < deadline;) {
      r = http(url, request);
      if (r.status == status)
        break;
      std::this_thread::sleep_for(200ms);
    }
    return r;
  }

  // A file only its owner reads and writes (what token files and TLS keys must be).
  fs::path private_file(const std::string &name, const std::string &text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write);
    return path;
  }

  // polard started on `config` exits on its own with an error (within 20 s): its output.
  std::string expect_refused(const std::string &config) {
    test::ChildProcess polard({binary("daemon/polard"), "--config", config});
    polard.wait_for_output("\x01never", 20s); // reads until it exits
    EXPECT_FALSE(polard.running()) << "polard started:\n" << polard.output();
    return polard.output();
  }

  v1::StatusReply status(const std::string &control) { return test::ask_status(context_, control); }

  zmq::context_t context_{1};
  const std::string token_ = "0123456789abcdefghijklmnopqrstuvwxyzABCD";
};

TEST_F(WebServerTest, HealthFollowsTheCameraMetricsHasItsTypeAndRefusalsAreCounted) {
  const std::string serial = test::unique_serial("PW", "H");
  start_camera(serial);
  const auto ep = start_daemon_with_http(write_config(serial, "[http]\nendpoint = 127.0.0.1:0\n"));
  ASSERT_TRUE(daemon_);
  ASSERT_EQ(ep.http.rfind("http://127.0.0.1:", 0), 0u) << ep.http;
  EXPECT_NE(ep.http, "http://127.0.0.1:0") << "the ephemeral port is resolved";

  const auto healthy = wait_for(ep.http + "/healthz", 200, 20s);
  ASSERT_EQ(healthy.status, 200u) << describe(healthy) << "\npolard:\n" << daemon_->output();
  EXPECT_EQ(healthy.content_type.rfind("text/plain", 0), 0u) << healthy.content_type;
  EXPECT_EQ(std::count(healthy.body.begin(), healthy.body.end(), '\n'), 1) << "one line: " << healthy.body;

  const auto metrics = http(ep.http + "/metrics");
  ASSERT_EQ(metrics.status, 200u) << describe(metrics);
  EXPECT_EQ(metrics.content_type, "text/plain; version=0.0.4; charset=utf-8");
  EXPECT_NE(metrics.body.find("polard_frames_published_total{"), std::string::npos) << metrics.body.substr(0, 2000);
  EXPECT_NE(metrics.body.find("camera_serial=\"" + serial + "\""), std::string::npos);

  const auto head = http(ep.http + "/healthz", HttpRequest().with_method("HEAD"));
  EXPECT_EQ(head.status, 200u) << describe(head);
  EXPECT_TRUE(head.body.empty());

  // Refused by the server before any handler, each with its status and one line of why.
  const auto missing = http(ep.http + "/no-such-page");
  EXPECT_EQ(missing.status, 404u) << describe(missing);
  const auto post = http(ep.http + "/metrics", HttpRequest().with_method("POST").with_body("x").want("Allow"));
  EXPECT_EQ(post.status, 405u) << describe(post);
  EXPECT_EQ(post.headers.at("Allow"), "GET, HEAD");
  const auto put = http(ep.http + "/healthz", HttpRequest().with_method("DELETE"));
  EXPECT_EQ(put.status, 405u) << describe(put);
  const auto twice = http(ep.http + "/metrics?view=a&view=b");
  EXPECT_EQ(twice.status, 400u) << describe(twice);
  EXPECT_NE(twice.body.find("'view' is given twice"), std::string::npos) << twice.body;
  const auto no_value = http(ep.http + "/metrics?view");
  EXPECT_EQ(no_value.status, 400u) << describe(no_value);
  const auto with_body = http(ep.http + "/metrics", HttpRequest().with_body("hello"));
  EXPECT_EQ(with_body.status, 413u) << describe(with_body);

  // StatusReply.http: as bound, the limits, and every request counted.
  const auto st = status(ep.control);
  ASSERT_TRUE(st.has_http());
  EXPECT_EQ(st.http().endpoint(), ep.http);
  EXPECT_FALSE(st.http().tls());
  EXPECT_FALSE(st.http().token_required());
  EXPECT_EQ(st.http().max_viewers(), 32u);
  EXPECT_DOUBLE_EQ(st.http().view_fps(), 10.0);
  EXPECT_GE(st.http().requests(), 10u);
  EXPECT_EQ(st.http().requests_denied(), 0u);
  EXPECT_GE(st.http().requests_rejected(), 6u) << "404, 405 x2, 400 x2, 413";
  EXPECT_GT(st.http().bytes_sent(), metrics.body.size());
  test::ChildProcess polarctl({binary("client/polarctl"), "status", "--endpoint", ep.control});
  EXPECT_EQ(polarctl.stop(0, 20s).value_or(-1), 0) << polarctl.output();
  EXPECT_NE(polarctl.output().find("web         " + ep.http + " (no TLS, no token), 0 viewers of 32, "),
            std::string::npos)
      << polarctl.output();
  // /metrics reads the same status: its http counters are there too.
  EXPECT_NE(http(ep.http + "/metrics").body.find("polard_http_requests"), std::string::npos)
      << "the http counters in /metrics (W3's names)";

  // The camera gone: 503 with the reason, within the camera's loss timeout and more.
  camera_.reset();
  const auto lost = wait_for(ep.http + "/healthz", 503, 15s);
  ASSERT_EQ(lost.status, 503u) << describe(lost);
  EXPECT_GT(lost.body.size(), 5u) << "a reason: " << lost.body;
  EXPECT_EQ(lost.body.back(), '\n');

  // SIGTERM stops polard with the web server (its thread, open connections) cleanly.
  EXPECT_EQ(daemon_->stop(SIGTERM, 10s), 0) << daemon_->output();
}

TEST_F(WebServerTest, ATokenIsRequiredByHeaderOrQueryAndComparedWhole) {
  const std::string serial = test::unique_serial("PW", "T");
  start_camera(serial);
  const fs::path token = private_file("http.token", token_ + "\n");
  const auto ep = start_daemon_with_http(
      write_config(serial, "[http]\nendpoint = 127.0.0.1:0\ntoken_file = " + token.string() + "\n"));
  ASSERT_TRUE(daemon_);

  const auto without = http(ep.http + "/metrics", HttpRequest().want("WWW-Authenticate"));
  EXPECT_EQ(without.status, 401u) << describe(without);
  EXPECT_EQ(without.headers.at("WWW-Authenticate").rfind("Bearer", 0), 0u);
  EXPECT_EQ(http(ep.http + "/no-such-page").status, 401u) << "no path is told apart without the token";
  const auto wrong = http(ep.http + "/metrics", bearer(token_ + "x"));
  EXPECT_EQ(wrong.status, 401u) << describe(wrong);
  const auto prefix = http(ep.http + "/metrics?token=" + token_.substr(0, 39));
  EXPECT_EQ(prefix.status, 401u) << "a prefix of the token: " << describe(prefix);
  const auto basic = http(ep.http + "/metrics", HttpRequest().with_header("Authorization", "Basic " + token_));
  EXPECT_EQ(basic.status, 401u) << describe(basic);

  const auto by_header = http(ep.http + "/metrics", bearer(token_));
  EXPECT_EQ(by_header.status, 200u) << describe(by_header);
  const auto query = http(ep.http + "/metrics?token=" + token_);
  EXPECT_EQ(query.status, 200u) << describe(query);
  const auto health = wait_for(ep.http + "/healthz?token=" + token_, 200, 20s);
  EXPECT_EQ(health.status, 200u) << describe(health);
  // The token is the server's: a handler's query never holds it, so an unknown path with
  // it is a 404, not a 401.
  EXPECT_EQ(http(ep.http + "/no-such-page?token=" + token_).status, 404u);

  const auto st = status(ep.control);
  EXPECT_TRUE(st.http().token_required());
  EXPECT_GE(st.http().requests_denied(), 5u);
}

TEST_F(WebServerTest, ServesHttpsWithTheConfiguredCertificate) {
  if (std::system("openssl version > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "the openssl CLI is not installed (apt-get install openssl)";
  const fs::path cert = dir_ / "http.crt", key = dir_ / "http.key";
  const std::string make = "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=127.0.0.1 -keyout " +
                           key.string() + " -out " + cert.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(make.c_str()), 0) << make;
  fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write);
  const fs::path token = private_file("http.token", token_);
  const std::string serial = test::unique_serial("PW", "S");
  // --check-config loads the pair as a start does: PEM framing around garbage is refused.
  const fs::path broken = private_file("broken.key", "-----BEGIN PRIVATE KEY-----\nAAAA\n-----END PRIVATE KEY-----\n");
  test::ChildProcess check({binary("daemon/polard"), "--check-config", "--config",
                            write_config(serial, "[http]\nendpoint = 127.0.0.1:0\ntls_certificate = " + cert.string() +
                                                     "\ntls_key = " + broken.string() + "\n")});
  EXPECT_EQ(check.stop(0, 20s).value_or(0), 1) << check.output();
  EXPECT_NE(check.output().find("[http] tls_certificate = '" + cert.string() + "', tls_key = '" + broken.string()),
            std::string::npos)
      << check.output();
  start_camera(serial);
  const auto ep = start_daemon_with_http(write_config(serial, "[http]\nendpoint = 127.0.0.1:0\ntls_certificate = " +
                                                        cert.string() + "\ntls_key = " + key.string() +
                                                        "\ntoken_file = " + token.string() + "\n"));
  ASSERT_TRUE(daemon_);
  ASSERT_EQ(ep.http.rfind("https://127.0.0.1:", 0), 0u) << ep.http;

  const HttpRequest trusted = bearer(token_).trusting(cert.string());
  const auto health = wait_for(ep.http + "/healthz", 200, 20s, trusted);
  EXPECT_EQ(health.status, 200u) << describe(health);
  const auto metrics = http(ep.http + "/metrics", trusted);
  EXPECT_EQ(metrics.status, 200u) << describe(metrics);
  // Without trusting the certificate the client refuses it; plain HTTP gets no answer.
  const auto untrusted = http(ep.http + "/healthz", bearer(token_));
  EXPECT_EQ(untrusted.status, 0u) << describe(untrusted);
  std::string plain = ep.http;
  plain.replace(0, 5, "http");
  const auto cleartext = http(plain + "/healthz", bearer(token_));
  EXPECT_NE(cleartext.status, 200u) << describe(cleartext);

  const auto st = status(ep.control);
  EXPECT_TRUE(st.http().tls());
  EXPECT_TRUE(st.http().token_required());
  EXPECT_EQ(st.http().endpoint(), ep.http);
}

// A plain TCP connection to 127.0.0.1:port that sends nothing.
struct IdleConnection {
  explicit IdleConnection(int port) : fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(std::uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected = fd >= 0 && ::connect(fd, reinterpret_cast<sockaddr *>(&a), sizeof a) == 0;
  }
  ~IdleConnection() {
    if (fd >= 0)
      ::close(fd);
  }
  IdleConnection(const IdleConnection &) = delete;
  IdleConnection &operator=(const IdleConnection &) = delete;
  int fd;
  bool connected = false;
};

TEST_F(WebServerTest, ConnectionsAreBoundedAndSilentOnesAreClosed) {
  // No camera needed: /metrics answers from status whatever the camera does.
  const auto ep = start_daemon_with_http(write_config(test::unique_serial("PW", "C"),
                                            "[http]\nendpoint = 127.0.0.1:0\nmax_viewers = 1\nstall_timeout_s = 1\n"));
  ASSERT_TRUE(daemon_);
  const int port = std::stoi(ep.http.substr(ep.http.rfind(':') + 1));

  // A connection that never sends a request is closed after stall_timeout_s + 5 s.
  {
    IdleConnection idle(port);
    ASSERT_TRUE(idle.connected);
    const timeval wait{15, 0};
    ::setsockopt(idle.fd, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait);
    const auto start = std::chrono::steady_clock::now();
    char byte = 0;
    EXPECT_EQ(::recv(idle.fd, &byte, 1, 0), 0) << "closed by polard, not a timeout here";
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_GT(seconds, 4.0);
    EXPECT_LT(seconds, 10.0);
  }

  // max_viewers + 32 = 33 connections at most: the 41st gets 503 at once.
  {
    std::vector<std::unique_ptr<IdleConnection>> held;
    for (int i = 0; i < 40; ++i) {
      held.push_back(std::make_unique<IdleConnection>(port));
      ASSERT_TRUE(held.back()->connected);
    }
    std::this_thread::sleep_for(500ms);
    const auto refused = http(ep.http + "/metrics");
    EXPECT_EQ(refused.status, 503u) << describe(refused);
    EXPECT_NE(refused.body.find("too many connections (33 at most"), std::string::npos) << refused.body;
  }
  // ... and once they are gone, requests are served again.
  const auto served = wait_for(ep.http + "/metrics", 200, 5s);
  EXPECT_EQ(served.status, 200u) << describe(served);
}

TEST_F(WebServerTest, AReloadSaysThatHttpChangesWaitForARestart) {
  const std::string serial = test::unique_serial("PW", "L");
  start_camera(serial);
  const std::string config = write_config(serial, "[http]\nendpoint = 127.0.0.1:0\n");
  const auto ep = start_daemon_with_http(config);
  ASSERT_TRUE(daemon_);
  std::ofstream(config, std::ios::app) << "view_fps = 2\n";
  v1::Request request;
  request.set_request_id(7);
  request.mutable_reload_config();
  const auto reply = test::ask_control(context_, ep.control, request);
  ASSERT_TRUE(reply.has_reload_config()) << reply.DebugString();
  const auto &r = reply.reload_config();
  EXPECT_NE(std::find(r.changed_keys().begin(), r.changed_keys().end(), "http.view_fps"), r.changed_keys().end())
      << r.DebugString();
  ASSERT_GE(r.warnings_size(), 1) << r.DebugString();
  EXPECT_NE(r.warnings(0).find("take effect at the next start of polard"), std::string::npos) << r.warnings(0);
  EXPECT_DOUBLE_EQ(status(ep.control).http().view_fps(), 10.0) << "the running server keeps its limits";
}

TEST_F(WebServerTest, ANonLoopbackEndpointNeedsTlsAndATokenOrTheInsecureFlag) {
  const std::string serial = test::unique_serial("PW", "R");
  // Without TLS and a token: refused at start, naming the key; the same by --check-config.
  const std::string open = write_config(serial, "[http]\nendpoint = 0.0.0.0:0\n");
  const std::string out = expect_refused(open);
  EXPECT_NE(out.find("[http] endpoint=0.0.0.0:0"), std::string::npos) << out;
  EXPECT_NE(out.find("tls_certificate"), std::string::npos) << out;
  EXPECT_NE(out.find("allow_insecure_remote"), std::string::npos) << out;
  test::ChildProcess check({binary("daemon/polard"), "--check-config", "--config", open});
  EXPECT_NE(check.stop(0, 20s).value_or(0), 0) << check.output();

  // A token file others may read is refused, naming the key and the fix.
  const fs::path token = dir_ / "open.token";
  std::ofstream(token) << token_;
  fs::permissions(token, fs::perms::owner_read | fs::perms::owner_write | fs::perms::others_read);
  const std::string readable =
      write_config(serial, "[http]\nendpoint = 127.0.0.1:0\ntoken_file = " + token.string() + "\n");
  const std::string out2 = expect_refused(readable);
  EXPECT_NE(out2.find("[http] token_file"), std::string::npos) << out2;
  EXPECT_NE(out2.find("chmod 600"), std::string::npos) << out2;

  // A port in use: start fails naming [http] endpoint.
  start_camera(serial);
  auto first = start_daemon_with_http(write_config(serial, "[http]\nendpoint = 127.0.0.1:0\n"));
  ASSERT_TRUE(daemon_);
  const std::string port = first.http.substr(first.http.rfind(':') + 1);
  const std::string taken = write_config(serial + "b", "[http]\nendpoint = 127.0.0.1:" + port + "\n");
  const std::string out3 = expect_refused(taken);
  EXPECT_NE(out3.find("[http] endpoint"), std::string::npos) << out3;
  daemon_.reset();

  // With allow_insecure_remote: served, with a warning at start, and status says so.
  const auto ep = start_daemon_with_http(
      write_config(serial, "[http]\nendpoint = 0.0.0.0:0\n[security]\nallow_insecure_remote = true\n"));
  ASSERT_TRUE(daemon_);
  EXPECT_NE(daemon_->output().find("serving [http] endpoint=0.0.0.0:0 without authentication"), std::string::npos)
      << daemon_->output();
  const std::string local = "http://127.0.0.1:" + ep.http.substr(ep.http.rfind(':') + 1);
  EXPECT_EQ(wait_for(local + "/metrics", 200, 10s).status, 200u);
  EXPECT_TRUE(status(ep.control).security().insecure_remote());
}

} // namespace
} // namespace polar
