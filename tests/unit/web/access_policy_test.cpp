// Issue 18: who may read the HTTP endpoint (web/access_policy.h): the token compared whole
// and in constant time, from "Authorization: Bearer" or ?token=; the TLS certificate loaded
// with its key; the non-loopback rule refused at load, naming the key.
#include "web/access_policy.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <unistd.h>

namespace polar::web {
namespace {

namespace fs = std::filesystem;

TEST(AccessPolicy, TokensCompareWhole) {
  EXPECT_TRUE(equal_in_constant_time("abc", "abc"));
  EXPECT_TRUE(equal_in_constant_time("", ""));
  EXPECT_FALSE(equal_in_constant_time("abc", "abd"));
  EXPECT_FALSE(equal_in_constant_time("abc", "ab"));
  EXPECT_FALSE(equal_in_constant_time("ab", "abc"));
  EXPECT_FALSE(equal_in_constant_time("", "a"));
  EXPECT_FALSE(equal_in_constant_time(std::string("a\0b", 3), "a")) << "no C-string comparison";
}

TEST(AccessPolicy, BearerHeadersAreReadAsTheSchemeSays) {
  EXPECT_EQ(bearer_token("Bearer abc"), "abc");
  EXPECT_EQ(bearer_token("bearer   abc  "), "abc");
  EXPECT_EQ(bearer_token("  BEARER\tabc"), "abc");
  EXPECT_FALSE(bearer_token("Basic abc"));
  EXPECT_FALSE(bearer_token("Bearerabc"));
  EXPECT_FALSE(bearer_token("Bearer"));
  EXPECT_FALSE(bearer_token(""));
}

class AccessPolicyFiles : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-access-policy-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write_private(const std::string &name, const std::string &text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    fs::permissions(p, fs::perms::owner_read | fs::perms::owner_write);
    return p.string();
  }
  DaemonConfig config(const std::string &endpoint) {
    DaemonConfig c;
    c.source = "t.conf";
    c.http.endpoint = endpoint;
    return c;
  }
  fs::path dir_;
};

TEST_F(AccessPolicyFiles, WithoutATokenEveryRequestPasses) {
  auto policy = AccessPolicy::load(config("127.0.0.1:0"));
  ASSERT_TRUE(policy.ok()) << policy.message();
  EXPECT_FALSE(policy->token_required());
  EXPECT_FALSE(policy->tls());
  EXPECT_TRUE(policy->allows(nullptr, std::nullopt));
}

TEST_F(AccessPolicyFiles, ATokenIsNeededByHeaderOrQuery) {
  const std::string token = "0123456789abcdefghijklmnopqrstuvwxyz";
  auto c = config("127.0.0.1:0");
  c.http.token_file = write_private("token", token + "\n");
  auto policy = AccessPolicy::load(c);
  ASSERT_TRUE(policy.ok()) << policy.message();
  EXPECT_TRUE(policy->token_required());
  EXPECT_FALSE(policy->allows(nullptr, std::nullopt));
  EXPECT_TRUE(policy->allows(("Bearer " + token).c_str(), std::nullopt));
  EXPECT_TRUE(policy->allows(nullptr, token));
  EXPECT_TRUE(policy->allows("Bearer wrong", token)) << "either way is enough";
  EXPECT_FALSE(policy->allows(("Basic " + token).c_str(), std::nullopt));
  EXPECT_FALSE(policy->allows(("Bearer " + token + "x").c_str(), std::string("x")));
  EXPECT_FALSE(policy->allows(nullptr, token.substr(1)));
  EXPECT_FALSE(policy->allows(nullptr, std::string()));
}

TEST_F(AccessPolicyFiles, TheNonLoopbackRuleIsCheckedAtLoad) {
  auto open = AccessPolicy::load(config("0.0.0.0:0"));
  ASSERT_FALSE(open.ok());
  EXPECT_NE(open.message().find("[http] endpoint=0.0.0.0:0"), std::string::npos) << open.message();
  auto flagged = config("0.0.0.0:0");
  flagged.security.allow_insecure_remote = true;
  EXPECT_TRUE(AccessPolicy::load(flagged).ok());
}

TEST_F(AccessPolicyFiles, TheCertificateIsLoadedWithItsKey) {
  if (std::system("openssl version > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "the openssl CLI is not installed (apt-get install openssl)";
  const fs::path cert = dir_ / "c.pem", key = dir_ / "k.pem";
  const std::string make = "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=polard -keyout " +
                           key.string() + " -out " + cert.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(make.c_str()), 0) << make;
  fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write);
  auto c = config("127.0.0.1:0");
  c.http.tls_certificate = cert.string();
  c.http.tls_key = key.string();
  auto policy = AccessPolicy::load(c);
  ASSERT_TRUE(policy.ok()) << policy.message();
  EXPECT_TRUE(policy->tls());
  ASSERT_NE(policy->certificate(), nullptr);
  const AccessPolicy copy = *policy;
  EXPECT_EQ(copy.certificate(), policy->certificate()) << "copies share the one certificate";

  // A key that is not PEM key material: refused naming both keys. (GLib does not check that
  // a well-formed key belongs to the certificate: such a pair fails at the TLS handshake.)
  const fs::path broken = dir_ / "broken.pem";
  std::ofstream(broken) << "-----BEGIN PRIVATE KEY-----\nAAAA\n-----END PRIVATE KEY-----\n";
  fs::permissions(broken, fs::perms::owner_read | fs::perms::owner_write);
  c.http.tls_key = broken.string();
  auto bad = AccessPolicy::load(c);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("[http] tls_certificate = '" + cert.string() + "', tls_key = '"), std::string::npos)
      << bad.message();
}

} // namespace
} // namespace polar::web
