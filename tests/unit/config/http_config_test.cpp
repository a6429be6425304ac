// Issue 18: [http] (the web endpoint): every key parsed with its range, errors naming the
// key, config_entries listing it; the checks against this machine (host, TLS files, token
// file) and the non-loopback rule, which needs TLS and a token, or allow_insecure_remote.
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <unistd.h>

#include "config/config_checks.h"
#include "config/daemon_config.h"

namespace polar {
namespace {

namespace fs = std::filesystem;

const std::string kBase = "[camera]\nserial = S1\n";

DaemonConfig parsed(const std::string &http) {
  auto c = parse_daemon_config(kBase + http, "t.conf");
  EXPECT_TRUE(c.ok()) << c.message();
  return c.ok() ? *c : DaemonConfig{};
}

std::string refused(const std::string &http) {
  auto c = parse_daemon_config(kBase + http, "t.conf");
  EXPECT_FALSE(c.ok()) << "accepted: " << http;
  return c.ok() ? "" : c.message();
}

TEST(HttpConfig, OffByDefaultAndEveryKeyParses) {
  const auto off = parsed("");
  EXPECT_FALSE(off.http.enabled());
  EXPECT_EQ(off.http.max_viewers, 32);
  for (const auto &e : config_entries(off))
    EXPECT_NE(e.section, "http") << "no [http] entries while it is off";

  const auto c = parsed("[http]\nendpoint = 127.0.0.1:8080\ntls_certificate = /etc/polard/http.crt\n"
                        "tls_key = /etc/polard/http.key\ntoken_file = /etc/polard/http.token\nmax_viewers = 4\n"
                        "view_fps = 2.5\nview_downscale = 4\njpeg_quality = 60\nstall_timeout_s = 30\n");
  EXPECT_TRUE(c.http.enabled());
  EXPECT_EQ(c.http.endpoint, "127.0.0.1:8080");
  EXPECT_EQ(c.http.tls_certificate, "/etc/polard/http.crt");
  EXPECT_EQ(c.http.tls_key, "/etc/polard/http.key");
  EXPECT_EQ(c.http.token_file, "/etc/polard/http.token");
  EXPECT_EQ(c.http.max_viewers, 4);
  EXPECT_DOUBLE_EQ(c.http.view_fps, 2.5);
  EXPECT_EQ(c.http.view_downscale, 4);
  EXPECT_EQ(c.http.jpeg_quality, 60);
  EXPECT_EQ(c.http.stall_timeout_s, 30);
  std::vector<std::string> keys;
  for (const auto &e : config_entries(c))
    if (e.section == "http")
      keys.push_back(e.key + "=" + e.value);
  EXPECT_EQ(keys, (std::vector<std::string>{"endpoint=127.0.0.1:8080", "jpeg_quality=60", "max_viewers=4",
                                            "stall_timeout_s=30", "tls_certificate=/etc/polard/http.crt",
                                            "tls_key=/etc/polard/http.key", "token_file=/etc/polard/http.token",
                                            "view_downscale=4", "view_fps=2.5"}));
}

TEST(HttpConfig, EndpointsOfEveryAcceptedForm) {
  for (const char *e : {"127.0.0.1:0", "0.0.0.0:8080", "localhost:80", "[::1]:8080", "camera-pc.lab:65535"})
    EXPECT_EQ(parsed(std::string("[http]\nendpoint = ") + e + "\n").http.endpoint, e);
}

TEST(HttpConfig, BadValuesNameTheKeyAndWhatIsAccepted) {
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      {"endpoint = 127.0.0.1", "[http] endpoint = '127.0.0.1' is invalid: expected HOST:PORT"},
      {"endpoint = http://127.0.0.1:80", "no scheme"},
      {"endpoint = 127.0.0.1:70000", "port '70000'"},
      {"endpoint = 127.0.0.1:8o", "port '8o'"},
      {"endpoint = :8080", "no host"},
      {"endpoint = ::1:8080", "in brackets"},
      {"endpoint = a b:80", "not an address or a host name"},
      {"endpoint =", "[http] endpoint = '' is invalid"},
      {"endpoint = 127.0.0.1:1\nmax_viewers = 0", "[http] max_viewers = '0' is invalid: expected a decimal integer in [1, 256]"},
      {"endpoint = 127.0.0.1:1\nview_fps = 61", "[http] view_fps = '61'"},
      {"endpoint = 127.0.0.1:1\nview_downscale = 3", "[http] view_downscale = '3' is invalid: expected 0 (the smallest"},
      {"endpoint = 127.0.0.1:1\njpeg_quality = 5", "[http] jpeg_quality = '5'"},
      {"endpoint = 127.0.0.1:1\nstall_timeout_s = 0", "[http] stall_timeout_s = '0'"},
      {"endpoint = 127.0.0.1:1\ntls_certificate = /a.crt", "tls_certificate is set without tls_key"},
      {"endpoint = 127.0.0.1:1\ntls_key = /a.key", "tls_key is set without tls_certificate"},
      {"endpoint = 127.0.0.1:1\ntoken_file = token", "[http] token_file = 'token' is invalid: expected an absolute file path"},
      {"token_file = /t", "need [http] endpoint"},
      {"listen = 127.0.0.1:1", "unknown key 'listen' in [http]; accepted keys: endpoint, jpeg_quality"},
  };
  for (const auto &c : cases) {
    const std::string message = refused("[http]\n" + c.text + "\n");
    EXPECT_NE(message.find(c.expected), std::string::npos) << c.text << "\n -> " << message;
  }
}

TEST(HttpConfig, LoopbackIsTheHostsOnlyThisMachineReaches) {
  for (const char *e : {"127.0.0.1:80", "127.1:80", "localhost:80", "[::1]:80"})
    EXPECT_TRUE(http_endpoint_is_loopback(e)) << e;
  for (const char *e : {"0.0.0.0:80", "192.168.1.2:80", "lo:80", "camera-pc:80", "[::]:80", ""})
    EXPECT_FALSE(http_endpoint_is_loopback(e)) << e;
}

TEST(HttpConfig, ANonLoopbackEndpointNeedsTlsAndATokenOrTheFlag) {
  const std::string remote = "[http]\nendpoint = 0.0.0.0:8080\n";
  const auto open = parsed(remote);
  ASSERT_TRUE(first_remote_endpoint(open));
  EXPECT_EQ(*first_remote_endpoint(open), std::make_pair(std::string("http"), std::string("0.0.0.0:8080")));
  EXPECT_EQ(first_unprotected_endpoint(open)->first, "http");
  EXPECT_FALSE(insecure_remote(open)) << "refused, not insecure: no flag";
  auto s = check_remote_access(open);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("[http] endpoint=0.0.0.0:8080 can be reached from other machines without TLS"),
            std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("allow_insecure_remote"), std::string::npos);
  EXPECT_FALSE(check_http_remote_access(open).ok());

  const auto tls_only = parsed(remote + "tls_certificate = /c\ntls_key = /k\n");
  s = check_remote_access(tls_only);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("without a token"), std::string::npos) << s.message();

  const auto secured = parsed(remote + "tls_certificate = /c\ntls_key = /k\ntoken_file = /t\n");
  EXPECT_TRUE(http_secured(secured.http));
  EXPECT_TRUE(check_remote_access(secured).ok());
  EXPECT_FALSE(first_unprotected_endpoint(secured));
  EXPECT_FALSE(insecure_remote(secured));

  const auto flagged = parsed(remote + "[security]\nallow_insecure_remote = true\n");
  EXPECT_TRUE(check_remote_access(flagged).ok());
  EXPECT_TRUE(insecure_remote(flagged)) << "served without TLS: polard warns";

  // CURVE covers ZeroMQ only: the HTTP endpoint still needs its own protection.
  auto curve = parse_daemon_config(kBase + "[security]\nserver_secret_key = /s\nauthorized_keys = /a\n" + remote,
                                   "t.conf");
  ASSERT_TRUE(curve.ok()) << curve.message();
  EXPECT_FALSE(check_remote_access(*curve).ok());

  EXPECT_TRUE(check_remote_access(parsed("[http]\nendpoint = 127.0.0.1:8080\n")).ok());
}

class HttpFiles : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-http-config-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string &name, const std::string &text, fs::perms perms = fs::perms::owner_read |
                                                                                        fs::perms::owner_write) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    fs::permissions(p, perms);
    return p.string();
  }
  fs::path dir_;
};

TEST_F(HttpFiles, TheTokenIsOneLineOfPrintableCharactersOnlyItsOwnerReads) {
  const std::string token(40, 'k');
  auto read = read_http_token(write("ok", token + "\n"));
  ASSERT_TRUE(read.ok()) << read.message();
  EXPECT_EQ(*read, token);
  EXPECT_EQ(*read_http_token(write("crlf", token + "\r\n")), token);

  auto short_one = read_http_token(write("short", std::string(31, 'k')));
  ASSERT_FALSE(short_one.ok());
  EXPECT_NE(short_one.message().find("[http] token_file = '"), std::string::npos) << short_one.message();
  EXPECT_NE(short_one.message().find("32 to 4096 printable"), std::string::npos) << short_one.message();
  EXPECT_NE(short_one.message().find("31 characters"), std::string::npos) << short_one.message();
  EXPECT_FALSE(read_http_token(write("blank", token + " x")).ok());
  EXPECT_FALSE(read_http_token(write("lines", token + "\n" + token + "\n")).ok());
  EXPECT_FALSE(read_http_token(write("empty", "")).ok());

  auto readable = read_http_token(write("readable", token, fs::perms::owner_read | fs::perms::others_read));
  ASSERT_FALSE(readable.ok());
  EXPECT_NE(readable.message().find("has mode 0404"), std::string::npos) << readable.message();
  EXPECT_NE(readable.message().find("chmod 600"), std::string::npos) << readable.message();
  EXPECT_TRUE(read_http_token(write("group", token, fs::perms::owner_read | fs::perms::group_read)).ok())
      << "the group may read it (a service group)";

  auto missing = read_http_token((dir_ / "none").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("none"), std::string::npos) << missing.message();
  auto fifo_dir = read_http_token(dir_.string());
  EXPECT_FALSE(fifo_dir.ok()) << "a directory is refused";
}

TEST_F(HttpFiles, CheckHttpLooksAtTheHostAndTheTlsFiles) {
  HttpConfig http;
  EXPECT_TRUE(check_http(http).ok()) << "off: nothing to check";
  http.endpoint = "127.0.0.1:0";
  EXPECT_TRUE(check_http(http).ok());
  http.endpoint = "192.0.2.1:8080"; // TEST-NET-1: no address of this host
  auto s = check_http(http);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("[http] endpoint = '192.0.2.1:8080': cannot bind"), std::string::npos) << s.message();

  http.endpoint = "127.0.0.1:0";
  http.tls_certificate = write("c.pem", "not a certificate\n");
  http.tls_key = write("k.pem", "-----BEGIN PRIVATE KEY-----\nAAAA\n-----END PRIVATE KEY-----\n");
  s = check_http(http);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("[http] tls_certificate"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("no PEM certificate"), std::string::npos) << s.message();
  http.tls_certificate = write("c2.pem", "-----BEGIN CERTIFICATE-----\nAAAA\n-----END CERTIFICATE-----\n");
  EXPECT_TRUE(check_http(http).ok()) << "the PEM framing; the content is the web server's to load";
  http.tls_key = write("k2.pem", "-----BEGIN PRIVATE KEY-----\nAAAA\n-----END PRIVATE KEY-----\n",
                       fs::perms::owner_read | fs::perms::owner_write | fs::perms::others_read);
  s = check_http(http);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("[http] tls_key"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("chmod 600"), std::string::npos) << s.message();
  http.tls_key = write("k3.pem", "-----BEGIN CERTIFICATE-----\nAAAA\n-----END CERTIFICATE-----\n");
  s = check_http(http);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no PEM private key"), std::string::npos) << s.message();
}

} // namespace
} // namespace polar
