// The subscriber list and the cut-off of removed keys (publish/subscriber_tracker.h), with
// the real FramePublisher, the real ZAP authenticator and CURVE subscribers over
// tcp://127.0.0.1: connections appear with their peer address (and key, one at a time),
// disappear when they go; after replace_keys a removed key's subscriber is cut off and its
// reconnect refused while another key's stream goes on; two keys from one address at once
// cannot be told apart, and revoking one of them still never lets it receive again.
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "polar/v1/frame.pb.h"
#include "publish/frame_publisher.h"
#include "random_frames.h"
#include "security/zap_authenticator.h"
#include "zmq_receive.h"

namespace {

using namespace polar;
using namespace polar::publish;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

security::CurveKeyPair keys() {
  char pub[41] = {}, sec[41] = {};
  EXPECT_EQ(zmq_curve_keypair(pub, sec), 0);
  return {pub, sec};
}

PublishedFrame small_frame(std::mt19937 &rng) {
  auto planes = std::make_shared<PolarPlanes>();
  test::fill_physical_planes(*planes, 8, 6, rng);
  PublishedFrame f;
  f.source.planes = planes;
  f.source.pixel_bits = 12;
  return f;
}

PublishConfig loopback_config(const std::string &endpoint = "tcp://127.0.0.1:*") {
  PublishConfig c;
  c.endpoints = {endpoint};
  c.planes = {"intensity"};
  c.dtype = PlaneDtype::F32;
  c.send_hwm = 1000;
  return c;
}

class SubscriberTrackerTest : public ::testing::Test {
protected:
  void SetUp() override {
    server_ = keys();
    for (const char *name : {"viewer", "leaver"})
      clients_[name] = keys();
  }

  security::AuthorizedKeys table(const std::vector<std::string> &names) {
    security::AuthorizedKeys t;
    for (const auto &n : names)
      EXPECT_TRUE(t.add({clients_.at(n).public_z85, security::Role::Subscribe, n, "test"}).ok());
    return t;
  }

  void start(bool curve, const std::vector<std::string> &names = {}, const std::string &endpoint = "tcp://127.0.0.1:*") {
    PublisherOptions options;
    if (curve) {
      auto zap = security::ZapAuthenticator::start(ctx_, table(names));
      ASSERT_TRUE(zap.ok()) << zap.message();
      zap_ = std::move(*zap);
      options.security = PublishSecurity{server_, zap_.get()};
    }
    auto pub = FramePublisher::create(ctx_, loopback_config(endpoint), "SN1", options);
    ASSERT_TRUE(pub.ok()) << pub.message();
    pub_ = std::move(*pub);
  }

  zmq::socket_t subscriber(const std::optional<std::string> &name) {
    zmq::socket_t s(ctx_, zmq::socket_type::sub);
    s.set(zmq::sockopt::linger, 0);
    s.set(zmq::sockopt::reconnect_ivl, 50);
    if (name) {
      s.set(zmq::sockopt::curve_serverkey, server_.public_z85);
      s.set(zmq::sockopt::curve_publickey, clients_.at(*name).public_z85);
      s.set(zmq::sockopt::curve_secretkey, clients_.at(*name).secret_z85);
    }
    s.set(zmq::sockopt::subscribe, "SN1/polar");
    s.connect(pub_->endpoints().front());
    return s;
  }

  // Publishes a frame every 10 ms until `done` says so or `timeout` passes.
  template <typename Done> bool publish_until(Done done, std::chrono::milliseconds timeout = 5s) {
    for (auto until = Clock::now() + timeout; Clock::now() < until;) {
      EXPECT_TRUE(pub_->publish(small_frame(rng_)).ok());
      if (done())
        return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

  // After a cut-off, frames sent before it may still be on their way; any frame published
  // after it must never arrive. Publishes for `window`, reading `sub`: the highest sequence
  // it received above `published_before_cut`, or 0.
  std::uint64_t received_after_cut(zmq::socket_t &sub, std::uint64_t published_before_cut,
                                   std::chrono::milliseconds window = 700ms) {
    std::uint64_t late = 0;
    publish_until(
        [&] {
          while (auto parts = test::receive(sub, 0ms)) {
            v1::FrameHeader h;
            if (parts->size() >= 2 && h.ParseFromArray((*parts)[1].data(), int((*parts)[1].size())) &&
                h.sequence() > published_before_cut)
              late = std::max<std::uint64_t>(late, h.sequence());
          }
          return false;
        },
        window);
    return late;
  }

  static bool received(zmq::socket_t &sub) {
    bool any = false;
    while (test::receive(sub, 0ms))
      any = true;
    return any;
  }

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto &s : pub_->subscribers())
      out.push_back(s.key_name);
    return out;
  }

  // Destroyed in reverse: the publisher (and its tracker) before the authenticator.
  zmq::context_t ctx_;
  security::CurveKeyPair server_;
  std::map<std::string, security::CurveKeyPair> clients_;
  std::unique_ptr<security::ZapAuthenticator> zap_;
  std::unique_ptr<FramePublisher> pub_;
  std::mt19937 rng_{15};
};

TEST_F(SubscriberTrackerTest, WithoutCurveConnectionsAreListedByAddressUntilTheyGo) {
  start(false);
  EXPECT_TRUE(pub_->subscribers().empty());
  {
    zmq::socket_t sub = subscriber(std::nullopt);
    ASSERT_TRUE(publish_until([&] { return pub_->subscribers().size() == 1; }));
    const auto s = pub_->subscribers().front();
    EXPECT_EQ(s.peer_address.rfind("127.0.0.1:", 0), 0u) << s.peer_address;
    EXPECT_TRUE(s.key_name.empty());
    EXPECT_FALSE(s.role.has_value());
    EXPECT_EQ(pub_->disconnect_unauthorised(), 0u); // nothing to check without keys
  }
  EXPECT_TRUE(publish_until([&] { return pub_->subscribers().empty(); })) << "a closed subscriber is still listed";
}

TEST_F(SubscriberTrackerTest, ARemovedKeyIsCutOffAndRefusedWhileAnotherKeepsReceiving) {
  start(true, {"viewer", "leaver"});
  zmq::socket_t viewer = subscriber("viewer");
  ASSERT_TRUE(publish_until([&] { return names() == std::vector<std::string>{"viewer"}; }));
  zmq::socket_t leaver = subscriber("leaver");
  ASSERT_TRUE(publish_until([&] { return names() == std::vector<std::string>{"viewer", "leaver"}; }));
  EXPECT_EQ(pub_->subscribers().back().role, security::Role::Subscribe);
  ASSERT_TRUE(publish_until([&] { return received(leaver); }));
  (void)received(viewer);

  const auto refused_before = zap_->counters().subscribe_denied;
  zap_->replace_keys(table({"viewer"}));
  // At once here, or by the tracker thread's own check within 100 ms (whichever is first).
  EXPECT_LE(pub_->disconnect_unauthorised(), 1u);
  const std::uint64_t published_at_cut = pub_->counters().messages;
  ASSERT_TRUE(publish_until([&] { return names() == std::vector<std::string>{"viewer"}; }))
      << "the removed key's connection is still listed";
  // Its reconnects meet the new table; what it had queued drains, then nothing comes.
  ASSERT_TRUE(publish_until([&] { return zap_->counters().subscribe_denied > refused_before; }));
  EXPECT_EQ(received_after_cut(leaver, published_at_cut), 0u)
      << "a removed key received a frame published after the cut-off (" << published_at_cut << ")";
  EXPECT_TRUE(publish_until([&] { return received(viewer); })) << "the kept key's stream stopped";
  EXPECT_EQ(pub_->disconnect_unauthorised(), 0u);
}

TEST_F(SubscriberTrackerTest, TwoKeysFromOneAddressAtOnceAreNotGuessedAndRevokingStillWorks) {
  start(true, {"viewer", "leaver"});
  // Both connect before the tracker sees either handshake: the connections cannot be told apart.
  zmq::socket_t viewer = subscriber("viewer");
  zmq::socket_t leaver = subscriber("leaver");
  ASSERT_TRUE(publish_until([&] { return received(viewer) && pub_->subscribers().size() == 2; }));
  ASSERT_TRUE(publish_until([&] { return received(leaver); }));
  // A name is shown only where it is not a guess: never one key on both connections.
  const auto shown = names();
  ASSERT_EQ(shown.size(), 2u);
  EXPECT_FALSE(!shown[0].empty() && shown[0] == shown[1]) << "both connections named " << shown[0];
  zap_->replace_keys(table({"viewer"}));
  // A candidate key removed cuts the connection off: both may go, never fewer than the leaver
  // (here or by the tracker thread's own check).
  EXPECT_LE(pub_->disconnect_unauthorised(), 2u);
  const std::uint64_t published_at_cut = pub_->counters().messages;
  ASSERT_TRUE(publish_until([&] { return pub_->subscribers().size() == 1; }, 5s))
      << "the leaver's connection should be gone and the viewer's back";
  EXPECT_EQ(received_after_cut(leaver, published_at_cut), 0u)
      << "a removed key received a frame published after the cut-off (" << published_at_cut << ")";
  // The viewer, cut off too if it was a candidate, reconnects with its key and receives again.
  (void)received(viewer);
  EXPECT_TRUE(publish_until([&] { return received(viewer); })) << "the kept key never received again";
  EXPECT_TRUE(publish_until([&] { return names() == std::vector<std::string>{"viewer"}; }))
      << "after the reconnect the viewer's key should be known";
}

// IPC: ZAP names the peer ":uid:gid:pid", and so does the tracker, so keys pair and a
// removed key is cut off there too.
TEST_F(SubscriberTrackerTest, OverIpcKeysAreKnownAndARemovedOneIsCutOff) {
  const std::string path = "/tmp/polar-tracker-test-" + std::to_string(::getpid()) + ".ipc";
  start(true, {"viewer", "leaver"}, "ipc://" + path);
  zmq::socket_t leaver = subscriber("leaver");
  ASSERT_TRUE(publish_until([&] { return names() == std::vector<std::string>{"leaver"}; }));
  EXPECT_EQ(pub_->subscribers().front().peer_address.rfind("pid " + std::to_string(::getpid()) + " (uid ", 0), 0u)
      << pub_->subscribers().front().peer_address;
  ASSERT_TRUE(publish_until([&] { return received(leaver); }));
  zap_->replace_keys(table({"viewer"}));
  EXPECT_LE(pub_->disconnect_unauthorised(), 1u);
  const std::uint64_t published_at_cut = pub_->counters().messages;
  ASSERT_TRUE(publish_until([&] { return pub_->subscribers().empty(); }, 5s)) << "the removed key is still connected";
  EXPECT_EQ(received_after_cut(leaver, published_at_cut), 0u)
      << "a removed key received a frame published after the cut-off (" << published_at_cut << ")";
  pub_.reset();
  ::unlink(path.c_str());
}

} // namespace
