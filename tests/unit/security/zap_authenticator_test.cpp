// polard's ZAP handler (security/zap_authenticator.h) under libzmq's own CURVE: real
// ROUTER/DEALER and PUB/SUB pairs over tcp://127.0.0.1 (ephemeral ports), and raw ZAP
// requests for the replies the handshakes do not show.
#include "security/zap_authenticator.h"

#include <atomic>
#include <chrono>
#include <cstring>
#include <gtest/gtest.h>
#include <thread>
#include <zmq.h>

namespace polar::security {
namespace {

using namespace std::chrono_literals;

constexpr const char *kClientPublic = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";

AuthorizedKeys table(std::initializer_list<std::pair<std::string, Role>> keys) {
  AuthorizedKeys out;
  int n = 0;
  for (const auto &[key, role] : keys) {
    ++n;
    EXPECT_TRUE(out.add({key, role, "key-" + std::to_string(n), "test:" + std::to_string(n)}).ok());
  }
  return out;
}

// Waits until `done` holds, at most 5 s.
template <typename F> bool eventually(F done) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline)
      return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

class ZapAuthenticatorTest : public ::testing::Test {
protected:
  void SetUp() override {
    auto s = generate_key_pair(), a = generate_key_pair(), b = generate_key_pair();
    ASSERT_TRUE(s.ok() && a.ok() && b.ok()) << s.message();
    server_ = *s;
    known_ = *a;
    unknown_ = *b;
  }

  // A CURVE server socket of the daemon's context, bound on an ephemeral port.
  zmq::socket_t server_socket(zmq::socket_type type, const char *domain, std::string &endpoint) {
    zmq::socket_t socket(daemon_context_, type);
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::rcvtimeo, 5000);
    EXPECT_TRUE(make_curve_server(socket, server_, domain).ok());
    socket.bind("tcp://127.0.0.1:*");
    endpoint = socket.get(zmq::sockopt::last_endpoint);
    return socket;
  }
  // A client as a remote polarctl makes it: another context, CURVE client options.
  zmq::socket_t client_socket(zmq::socket_type type, const CurveKeyPair &keys, const std::string &endpoint) {
    zmq::socket_t socket(client_context_, type);
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::rcvtimeo, 5000);
    socket.set(zmq::sockopt::curve_serverkey, server_.public_z85);
    socket.set(zmq::sockopt::curve_publickey, keys.public_z85);
    socket.set(zmq::sockopt::curve_secretkey, keys.secret_z85);
    socket.connect(endpoint);
    return socket;
  }

  zmq::context_t daemon_context_, client_context_;
  CurveKeyPair server_, known_, unknown_;
};

TEST_F(ZapAuthenticatorTest, AKnownKeyIsAcceptedAndItsRequestsCarryItsPublicKeyAsUserId) {
  auto auth = ZapAuthenticator::start(daemon_context_, table({{known_.public_z85, Role::Read}}));
  ASSERT_TRUE(auth.ok()) << auth.message();
  std::string endpoint;
  zmq::socket_t router = server_socket(zmq::socket_type::router, kControlZapDomain, endpoint);
  zmq::socket_t dealer = client_socket(zmq::socket_type::dealer, known_, endpoint);
  dealer.send(zmq::str_buffer("status"), zmq::send_flags::none);
  zmq::message_t identity, request;
  ASSERT_TRUE(router.recv(identity)) << "no request within 5 s";
  ASSERT_TRUE(identity.more());
  ASSERT_TRUE(router.recv(request));
  EXPECT_EQ(request.to_string(), "status");
  EXPECT_STREQ(request.gets("User-Id"), known_.public_z85.c_str());
  const ZapCounters counters = (*auth)->counters();
  EXPECT_EQ(counters.accepted, 1u);
  EXPECT_EQ(counters.control_denied, 0u);
  EXPECT_TRUE((*auth)->take_accepted_handshakes().empty()) << "control handshakes are not subscribers";
  ASSERT_TRUE((*auth)->lookup(known_.public_z85));
  EXPECT_EQ((*auth)->lookup(known_.public_z85)->role, Role::Read);
  EXPECT_EQ((*auth)->key_count(), 1u);
}

TEST_F(ZapAuthenticatorTest, AnUnknownKeyIsRefusedWithStatus400AndCounted) {
  auto auth = ZapAuthenticator::start(daemon_context_, table({{known_.public_z85, Role::Control}}));
  ASSERT_TRUE(auth.ok()) << auth.message();
  std::string endpoint;
  zmq::socket_t router = server_socket(zmq::socket_type::router, kControlZapDomain, endpoint);
  zmq::socket_t dealer(client_context_, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::curve_serverkey, server_.public_z85);
  dealer.set(zmq::sockopt::curve_publickey, unknown_.public_z85);
  dealer.set(zmq::sockopt::curve_secretkey, unknown_.secret_z85);
  // The client sees the refusal as HANDSHAKE_FAILED_AUTH with ZAP's status code: what
  // polarctl's monitor turns into "did not accept this key".
  ASSERT_EQ(zmq_socket_monitor(dealer.handle(), "inproc://zap-test-monitor", ZMQ_EVENT_HANDSHAKE_FAILED_AUTH), 0);
  zmq::socket_t monitor(client_context_, zmq::socket_type::pair);
  monitor.set(zmq::sockopt::rcvtimeo, 5000);
  monitor.connect("inproc://zap-test-monitor");
  dealer.connect(endpoint);
  dealer.send(zmq::str_buffer("set_feature"), zmq::send_flags::none);
  zmq::message_t event, address;
  ASSERT_TRUE(monitor.recv(event)) << "no HANDSHAKE_FAILED_AUTH within 5 s";
  ASSERT_TRUE(monitor.recv(address));
  ASSERT_GE(event.size(), 6u);
  std::uint16_t id = 0;
  std::uint32_t value = 0;
  std::memcpy(&id, event.data(), 2);
  std::memcpy(&value, static_cast<const char *>(event.data()) + 2, 4);
  EXPECT_EQ(id, ZMQ_EVENT_HANDSHAKE_FAILED_AUTH);
  EXPECT_EQ(value, 400u);
  EXPECT_TRUE(eventually([&] { return (*auth)->counters().control_denied >= 1; }));
  EXPECT_EQ((*auth)->counters().subscribe_denied, 0u);
  EXPECT_EQ((*auth)->counters().accepted, 0u);
  router.set(zmq::sockopt::rcvtimeo, 200);
  zmq::message_t nothing;
  EXPECT_FALSE(router.recv(nothing)) << "a refused client's request must not arrive";
  zmq_socket_monitor(dealer.handle(), nullptr, 0);
}

TEST_F(ZapAuthenticatorTest, ReplacedKeysDecideTheNextHandshakes) {
  auto auth = ZapAuthenticator::start(daemon_context_, table({{known_.public_z85, Role::Control}}));
  ASSERT_TRUE(auth.ok()) << auth.message();
  std::string endpoint;
  zmq::socket_t router = server_socket(zmq::socket_type::router, kControlZapDomain, endpoint);
  zmq::socket_t before = client_socket(zmq::socket_type::dealer, known_, endpoint);
  before.send(zmq::str_buffer("one"), zmq::send_flags::none);
  zmq::message_t identity, request;
  ASSERT_TRUE(router.recv(identity));
  ASSERT_TRUE(router.recv(request));

  // Reload: the known key is removed, the unknown one added.
  (*auth)->replace_keys(table({{unknown_.public_z85, Role::Subscribe}}));
  EXPECT_FALSE((*auth)->lookup(known_.public_z85));
  ASSERT_TRUE((*auth)->lookup(unknown_.public_z85));
  EXPECT_EQ((*auth)->lookup(unknown_.public_z85)->role, Role::Subscribe);

  zmq::socket_t added = client_socket(zmq::socket_type::dealer, unknown_, endpoint);
  added.send(zmq::str_buffer("two"), zmq::send_flags::none);
  ASSERT_TRUE(router.recv(identity)) << "the added key gets in";
  ASSERT_TRUE(router.recv(request));
  EXPECT_EQ(request.to_string(), "two");
  EXPECT_STREQ(request.gets("User-Id"), unknown_.public_z85.c_str());

  zmq::socket_t removed = client_socket(zmq::socket_type::dealer, known_, endpoint);
  removed.send(zmq::str_buffer("three"), zmq::send_flags::none);
  EXPECT_TRUE(eventually([&] { return (*auth)->counters().control_denied >= 1; })) << "the removed key is refused";

  // ZAP runs at the handshake only: the removed key's open connection still delivers
  // (the control server checks the current table on each request; H2 disconnects
  // removed subscribers).
  before.send(zmq::str_buffer("four"), zmq::send_flags::none);
  ASSERT_TRUE(router.recv(identity));
  ASSERT_TRUE(router.recv(request));
  EXPECT_EQ(request.to_string(), "four");
  EXPECT_STREQ(request.gets("User-Id"), known_.public_z85.c_str());
  EXPECT_EQ((*auth)->counters().accepted, 2u);
}

TEST_F(ZapAuthenticatorTest, PublishHandshakesAreListedInOrderForTheSubscriberList) {
  auto auth = ZapAuthenticator::start(daemon_context_, table({{known_.public_z85, Role::Subscribe}}));
  ASSERT_TRUE(auth.ok()) << auth.message();
  std::string endpoint;
  zmq::socket_t pub = server_socket(zmq::socket_type::pub, kPublishZapDomain, endpoint);
  zmq::socket_t sub = client_socket(zmq::socket_type::sub, known_, endpoint);
  sub.set(zmq::sockopt::subscribe, "");
  sub.set(zmq::sockopt::rcvtimeo, 20);
  zmq::socket_t refused = client_socket(zmq::socket_type::sub, unknown_, endpoint);
  refused.set(zmq::sockopt::subscribe, "");
  refused.set(zmq::sockopt::rcvtimeo, 0);
  // PUB drops messages until the subscription arrives: publish until one is received.
  zmq::message_t frame;
  EXPECT_TRUE(eventually([&] {
    pub.send(zmq::str_buffer("frame"), zmq::send_flags::dontwait);
    return sub.recv(frame).has_value();
  }));
  EXPECT_EQ(frame.to_string(), "frame");
  EXPECT_TRUE(eventually([&] { return (*auth)->counters().subscribe_denied >= 1; }));
  EXPECT_FALSE(refused.recv(frame)) << "a refused subscriber receives nothing";
  EXPECT_EQ((*auth)->counters().control_denied, 0u);
  const auto accepted = (*auth)->take_accepted_handshakes();
  ASSERT_EQ(accepted.size(), 1u);
  EXPECT_EQ(accepted[0].domain, kPublishZapDomain);
  EXPECT_EQ(accepted[0].peer_address, "127.0.0.1");
  EXPECT_EQ(accepted[0].public_z85, known_.public_z85);
  EXPECT_TRUE((*auth)->take_accepted_handshakes().empty()) << "taken once";
}

// Raw ZAP requests, as libzmq sends them, and the handler's replies frame by frame.
std::vector<std::string> zap_exchange(zmq::context_t &context, const std::vector<std::string> &frames) {
  zmq::socket_t req(context, zmq::socket_type::req);
  req.set(zmq::sockopt::linger, 0);
  req.set(zmq::sockopt::rcvtimeo, 5000);
  req.connect(kZapEndpoint);
  for (std::size_t i = 0; i < frames.size(); ++i)
    req.send(zmq::buffer(frames[i]), i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  std::vector<std::string> reply;
  zmq::message_t part;
  do {
    if (!req.recv(part))
      return {"(no reply)", "", "(no reply)"};
    reply.push_back(part.to_string());
  } while (part.more());
  return reply;
}

std::string binary_key(const std::string &z85) {
  std::string bytes(32, '\0');
  EXPECT_NE(zmq_z85_decode(reinterpret_cast<std::uint8_t *>(bytes.data()), z85.c_str()), nullptr);
  return bytes;
}

TEST_F(ZapAuthenticatorTest, RepliesFollowZap10) {
  auto auth = ZapAuthenticator::start(daemon_context_, table({{kClientPublic, Role::Read}}));
  ASSERT_TRUE(auth.ok()) << auth.message();
  const std::string key = binary_key(kClientPublic);
  EXPECT_EQ(zap_exchange(daemon_context_, {"1.0", "17", kControlZapDomain, "10.0.0.5", "", "CURVE", key}),
            (std::vector<std::string>{"1.0", "17", "200", "OK", kClientPublic, ""}));
  const std::string other = binary_key(server_.public_z85);
  EXPECT_EQ(zap_exchange(daemon_context_, {"1.0", "18", kPublishZapDomain, "10.0.0.6", "", "CURVE", other}),
            (std::vector<std::string>{"1.0", "18", "400", "key not authorised", "", ""}));
  EXPECT_EQ(zap_exchange(daemon_context_, {"1.0", "19", kControlZapDomain, "10.0.0.7", "", "NULL"}),
            (std::vector<std::string>{"1.0", "19", "400", "mechanism NULL not accepted: CURVE only", "", ""}));
  EXPECT_EQ(zap_exchange(daemon_context_, {"1.0", "20", kControlZapDomain, "10.0.0.7", "", "CURVE", "short"}),
            (std::vector<std::string>{"1.0", "20", "400", "mechanism CURVE not accepted: CURVE only", "", ""}))
      << "a credential that is not a 32-byte key is no key";
  EXPECT_EQ(zap_exchange(daemon_context_, {"2.0", "21", kControlZapDomain, "", "", "CURVE", key})[2], "500");
  EXPECT_EQ(zap_exchange(daemon_context_, {"1.0", "22"})[2], "500");
  const ZapCounters counters = (*auth)->counters();
  EXPECT_EQ(counters.accepted, 1u);
  EXPECT_EQ(counters.subscribe_denied, 1u);
  EXPECT_EQ(counters.control_denied, 2u);
  EXPECT_EQ(counters.requests_denied, 0u);
  EXPECT_TRUE((*auth)->take_accepted_handshakes().empty());
  EXPECT_EQ(zap_exchange(daemon_context_, {"1.0", "23", kPublishZapDomain, "10.0.0.8", "", "CURVE", key})[2], "200");
  const auto accepted = (*auth)->take_accepted_handshakes();
  ASSERT_EQ(accepted.size(), 1u);
  EXPECT_EQ(accepted[0].peer_address, "10.0.0.8");
}

TEST_F(ZapAuthenticatorTest, RequestDenialsAreCountedForKnownAndRemovedKeys) {
  auto auth = ZapAuthenticator::start(daemon_context_, table({{kClientPublic, Role::Subscribe}}));
  ASSERT_TRUE(auth.ok()) << auth.message();
  (*auth)->note_request_denied(kClientPublic, "snapshot", Role::Read);
  (*auth)->note_request_denied(kClientPublic, "snapshot", Role::Read); // logged once a minute, counted always
  (*auth)->note_request_denied(server_.public_z85, "set_feature", Role::Control);
  EXPECT_EQ((*auth)->counters().requests_denied, 3u);
  EXPECT_EQ((*auth)->counters().control_denied, 0u);
}

// Every member is safe from any thread: reloads and status reads while handshakes run.
TEST_F(ZapAuthenticatorTest, ReloadsAndReadsFromOtherThreadsDuringHandshakes) {
  auto other = generate_key_pair();
  ASSERT_TRUE(other.ok());
  auto auth = ZapAuthenticator::start(daemon_context_, table({{known_.public_z85, Role::Read}}));
  ASSERT_TRUE(auth.ok()) << auth.message();
  ZapAuthenticator &zap = **auth;
  std::atomic<bool> stop{false};
  std::atomic<int> reloads{0};
  std::thread reloader([&] {
    for (int i = 0; !stop; ++i, ++reloads)
      zap.replace_keys(i % 2 ? table({{known_.public_z85, Role::Read}})
                             : table({{other->public_z85, Role::Control}, {known_.public_z85, Role::Control}}));
  });
  std::thread reader([&] {
    while (!stop) {
      EXPECT_TRUE(zap.lookup(known_.public_z85).has_value()) << "in every table";
      EXPECT_GE(zap.key_count(), 1u);
      (void)zap.counters();
      (void)zap.take_accepted_handshakes();
      zap.note_request_denied(other->public_z85, "set_feature", Role::Control);
    }
  });
  std::string endpoint;
  zmq::socket_t router = server_socket(zmq::socket_type::router, kControlZapDomain, endpoint);
  constexpr int kClients = 20;
  for (int i = 0; i < kClients; ++i) {
    zmq::socket_t dealer = client_socket(zmq::socket_type::dealer, known_, endpoint);
    dealer.send(zmq::buffer("request " + std::to_string(i)), zmq::send_flags::none);
    zmq::message_t identity, request;
    ASSERT_TRUE(router.recv(identity)) << "client " << i;
    ASSERT_TRUE(router.recv(request));
    EXPECT_EQ(request.to_string(), "request " + std::to_string(i));
    EXPECT_STREQ(request.gets("User-Id"), known_.public_z85.c_str());
  }
  stop = true;
  reloader.join();
  reader.join();
  EXPECT_GT(reloads.load(), 0);
  EXPECT_EQ(zap.counters().accepted, std::uint64_t(kClients));
  EXPECT_EQ(zap.counters().control_denied, 0u);
  EXPECT_GT(zap.counters().requests_denied, 0u);
}

TEST_F(ZapAuthenticatorTest, OneHandlerPerContext) {
  auto first = ZapAuthenticator::start(daemon_context_, {});
  ASSERT_TRUE(first.ok()) << first.message();
  auto second = ZapAuthenticator::start(daemon_context_, {});
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.message().find("inproc://zeromq.zap.01"), std::string::npos) << second.message();
  EXPECT_NE(second.message().find("another handler is bound in this ZeroMQ context"), std::string::npos)
      << second.message();
  first->reset(); // stopped and unbound: a new one may start
  auto third = ZapAuthenticator::start(daemon_context_, {});
  EXPECT_TRUE(third.ok()) << third.message();
  // And the new one answers.
  EXPECT_EQ(zap_exchange(daemon_context_, {"1.0", "1", kControlZapDomain, "", "", "NULL"})[2], "400");
}

TEST_F(ZapAuthenticatorTest, MakeCurveServerNeedsASecretKey) {
  zmq::socket_t socket(daemon_context_, zmq::socket_type::pub);
  const Status missing = make_curve_server(socket, {server_.public_z85, ""}, kPublishZapDomain);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("no valid secret key"), std::string::npos) << missing.message();
  ASSERT_TRUE(make_curve_server(socket, server_, kPublishZapDomain).ok());
  EXPECT_EQ(socket.get(zmq::sockopt::curve_server), 1);
  EXPECT_EQ(socket.get(zmq::sockopt::zap_domain), kPublishZapDomain);
  EXPECT_EQ(socket.get(zmq::sockopt::mechanism), ZMQ_CURVE);
}

} // namespace
} // namespace polar::security
