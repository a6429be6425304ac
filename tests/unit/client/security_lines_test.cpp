// The security lines of `polarctl status` (client/security_lines.h).
#include <gtest/gtest.h>

#include "security_lines.h"

namespace polarctl {
namespace {

TEST(SecurityLines, AnOldPolardWithoutSecurityStatsPrintsNothing) {
  EXPECT_TRUE(security_lines(polar::v1::SecurityStats()).empty());
}

TEST(SecurityLines, CurveShowsKeysRefusalsAndSubscribersByName) {
  polar::v1::SecurityStats s;
  s.set_mechanism("curve");
  s.set_authorized_keys(3);
  s.set_subscribe_denied(4);
  s.set_control_denied(5);
  s.set_requests_denied(6);
  s.set_handshakes_failed(2);
  auto *alice = s.add_subscribers();
  alice->set_key_name("alice-laptop");
  alice->set_role("read");
  alice->set_peer_address("10.0.0.7");
  s.add_subscribers()->set_peer_address("10.0.0.8"); // two handshakes at once: name unknown
  const auto lines = security_lines(s);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "security    curve, 3 authorised keys; refused: 4 subscribe and 5 control handshakes, "
                      "2 clients without a key, 6 requests for their key's role");
  EXPECT_EQ(lines[1], "subscriber  alice-laptop (read) from 10.0.0.7");
  EXPECT_EQ(lines[2], "subscriber  (key not known) from 10.0.0.8");
  s.set_authorized_keys(1);
  EXPECT_EQ(security_lines(s)[0].find("security    curve, 1 authorised key; refused"), 0u) << security_lines(s)[0];
}

TEST(SecurityLines, NullSaysWhetherOtherMachinesCanReachIt) {
  polar::v1::SecurityStats s;
  s.set_mechanism("null");
  auto lines = security_lines(s);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("no authentication; loopback"), std::string::npos) << lines[0];
  s.set_insecure_remote(true);
  lines = security_lines(s);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("WITHOUT authentication"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("allow_insecure_remote = true"), std::string::npos) << lines[0];
  s.add_subscribers()->set_peer_address("127.0.0.1:40000");
  lines = security_lines(s);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1], "subscriber  (no key) from 127.0.0.1:40000");
}

} // namespace
} // namespace polarctl
