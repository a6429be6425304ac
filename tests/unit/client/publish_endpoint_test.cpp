// Where polarctl record subscribes (client/publish_endpoint.h): the endpoint polard bound,
// made reachable from the host polarctl already talks to.
#include <gtest/gtest.h>

#include "publish_endpoint.h"

namespace polarctl {
namespace {

TEST(PublishEndpoint, TcpHost) {
  const struct {
    const char *endpoint, *host;
  } cases[] = {
      {"tcp://127.0.0.1:5555", "127.0.0.1"}, {"tcp://camera-pc.lab:5555", "camera-pc.lab"},
      {"tcp://*:5555", "*"},                 {"tcp://[::]:5555", "[::]"},
      {"tcp://host", ""} /* no port */,      {"ipc:///run/polard.sock", ""},
      {"", ""},
  };
  for (const auto &c : cases)
    EXPECT_EQ(tcp_host(c.endpoint), c.host) << c.endpoint;
}

TEST(PublishEndpoint, WildcardsAreReachedAtTheControlHost) {
  const std::string control = "tcp://10.1.2.3:5556";
  EXPECT_EQ(reachable_publish_endpoint("tcp://0.0.0.0:5555", control), "tcp://10.1.2.3:5555");
  EXPECT_EQ(reachable_publish_endpoint("tcp://*:5555", control), "tcp://10.1.2.3:5555");
  EXPECT_EQ(reachable_publish_endpoint("tcp://[::]:41000", control), "tcp://10.1.2.3:41000");
  EXPECT_EQ(reachable_publish_endpoint("tcp://::1:5555", control), "tcp://::1:5555") << "not a wildcard";
}

TEST(PublishEndpoint, EverythingElseIsKept) {
  EXPECT_EQ(reachable_publish_endpoint("tcp://127.0.0.1:5555", "tcp://10.1.2.3:5556"), "tcp://127.0.0.1:5555");
  EXPECT_EQ(reachable_publish_endpoint("ipc:///run/p.sock", "tcp://10.1.2.3:5556"), "ipc:///run/p.sock");
  EXPECT_EQ(reachable_publish_endpoint("tcp://0.0.0.0:5555", "ipc:///run/c.sock"), "tcp://0.0.0.0:5555")
      << "no tcp host to put in";
}

} // namespace
} // namespace polarctl
