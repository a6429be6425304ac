// polarctl's client sockets against real libzmq CURVE and NULL servers (client/control_client.h,
// frame_subscriber.h, handshake_monitor.h, refusal_messages.h): what libzmq 4.3.4 reports
// for each mismatch of mechanism and key, and that each refusal is the documented message
// at once — never the "did not answer" of a timeout, which the 20 s timeouts here would give.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "control_client.h"
#include "curve_client.h"
#include "daemon_target.h"
#include "frame_subscriber.h"
#include "handshake_monitor.h"
#include "handshake_probe.h"
#include "security/curve_keys.h"

namespace polarctl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using polar::security::CurveKeyPair;

constexpr auto kLongTimeout = 20s; // a refusal must come long before it

CurveKeyPair new_pair() {
  auto pair = polar::security::generate_key_pair();
  EXPECT_TRUE(pair.ok()) << pair.message();
  return pair.ok() ? *pair : CurveKeyPair{};
}

// A ZAP handler (RFC 27) in `context` accepting exactly `keys`: 200 with the Z85 key as
// user id, else 400 — what polard's does, written out here so the client is tested alone.
class TestZapHandler {
public:
  TestZapHandler(zmq::context_t &context, std::set<std::string> keys) : socket_(context, zmq::socket_type::rep) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.bind("inproc://zeromq.zap.01");
    thread_ = std::thread([this, keys = std::move(keys)] { serve(keys); });
  }
  ~TestZapHandler() {
    stop_ = true;
    thread_.join();
  }
  TestZapHandler(const TestZapHandler &) = delete;
  TestZapHandler &operator=(const TestZapHandler &) = delete;

private:
  void serve(const std::set<std::string> &keys) {
    while (!stop_) {
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, 20ms) <= 0)
        continue;
      std::vector<zmq::message_t> request;
      if (!zmq::recv_multipart(socket_, std::back_inserter(request)) || request.size() < 6)
        continue;
      std::string z85;
      if (request[5].to_string_view() == "CURVE" && request.size() >= 7 && request[6].size() == 32) {
        char text[41] = {};
        zmq_z85_encode(text, static_cast<const std::uint8_t *>(request[6].data()), 32);
        z85 = text;
      }
      const bool known = keys.count(z85) != 0;
      std::array<zmq::const_buffer, 6> reply = {
          zmq::buffer(std::string_view("1.0")), zmq::buffer(request[1].data(), request[1].size()),
          zmq::buffer(std::string_view(known ? "200" : "400")),
          zmq::buffer(std::string_view(known ? "OK" : "key not authorised")),
          zmq::buffer(known ? std::string_view(z85) : std::string_view()), zmq::buffer(std::string_view())};
      zmq::send_multipart(socket_, reply);
    }
  }
  zmq::socket_t socket_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A server socket on tcp://127.0.0.1:<ephemeral>, CURVE (with `server` keys) or NULL.
struct TestServer {
  TestServer(zmq::context_t &context, zmq::socket_type type, const CurveKeyPair *server)
      : socket(context, type) {
    socket.set(zmq::sockopt::linger, 0);
    if (server) {
      socket.set(zmq::sockopt::curve_server, 1);
      socket.set(zmq::sockopt::curve_secretkey, server->secret_z85);
      socket.set(zmq::sockopt::zap_domain, "polar-test");
    }
    socket.bind("tcp://127.0.0.1:*");
    endpoint = socket.get(zmq::sockopt::last_endpoint);
  }
  zmq::socket_t socket;
  std::string endpoint;
};

CurveClient client_of(const CurveKeyPair &server, const CurveKeyPair &client) {
  CurveClient c;
  c.server_public_z85 = server.public_z85;
  c.client = client;
  c.files = {"/keys/server.key", "--server-key", "/keys/me.key_secret", "--client-key"};
  return c;
}

polar::v1::Request status_request_for_test() { return status_request("test"); }

class CurveHandshake : public ::testing::Test {
protected:
  zmq::context_t context_{1};
  CurveKeyPair server_keys_ = new_pair(), client_keys_ = new_pair(), stranger_keys_ = new_pair();
};

TEST_F(CurveHandshake, ANullClientOfACurveServerIsToldToPassKeys) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestServer server(context_, zmq::socket_type::router, &server_keys_);
  auto reply = exchange(server.endpoint, status_request_for_test(), kLongTimeout);
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.message(), "polard at " + server.endpoint +
                                 " requires a CURVE key: pass --server-key and --client-key (README, 'Remote access')");
}

TEST_F(CurveHandshake, ACurveClientOfANullServerIsToldToLeaveOutTheServerKey) {
  TestServer server(context_, zmq::socket_type::router, nullptr);
  const CurveClient curve = client_of(server_keys_, client_keys_);
  auto reply = exchange(server.endpoint, status_request_for_test(), kLongTimeout, &curve);
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.message(),
            "polard at " + server.endpoint + " does not use CURVE: leave out --server-key (given by --server-key)");
}

// What the monitor itself reports for a mechanism mismatch, connection after connection:
// MECHANISM_MISMATCH, or NO_DETAIL when the server closed first (the race handshake_probe.h
// settles). Both are seen on loopback; the counts are printed, not asserted.
TEST_F(CurveHandshake, AMismatchIsReportedAsMismatchOrAsNoDetail) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestServer server(context_, zmq::socket_type::router, &server_keys_);
  int mismatch = 0, no_detail = 0;
  for (int i = 0; i < 20; ++i) {
    zmq::context_t context(1);
    zmq::socket_t socket(context, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::linger, 0);
    auto monitor = HandshakeMonitor::attach(context, socket);
    ASSERT_TRUE(monitor.ok()) << monitor.message();
    socket.connect(server.endpoint);
    std::optional<HandshakeFailure> failure;
    const auto deadline = std::chrono::steady_clock::now() + kLongTimeout;
    while (!failure && std::chrono::steady_clock::now() < deadline) {
      zmq::pollitem_t item{(*monitor)->events().handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, 100ms);
      failure = (*monitor)->take_failure();
    }
    ASSERT_TRUE(failure.has_value()) << "no handshake event within " << kLongTimeout.count() << " s";
    EXPECT_FALSE((*monitor)->succeeded());
    if (failure->kind == HandshakeFailure::Kind::MechanismMismatch)
      ++mismatch;
    else if (failure->kind == HandshakeFailure::Kind::NoDetail)
      ++no_detail;
    else
      ADD_FAILURE() << "kind " << int(failure->kind) << " value " << failure->value;
  }
  std::printf("NULL client -> CURVE server, 20 connections: %d MECHANISM_MISMATCH, %d NO_DETAIL\n", mismatch,
              no_detail);
}

TEST_F(CurveHandshake, TheProbeTellsANullServerFromACurveServer) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestServer curve_server(context_, zmq::socket_type::router, &server_keys_);
  TestServer null_server(context_, zmq::socket_type::router, nullptr);
  const auto dealer = zmq::socket_type::dealer;
  EXPECT_EQ(probe_server_mechanism(curve_server.endpoint, dealer, kLongTimeout), ServerMechanism::NotNull);
  EXPECT_EQ(probe_server_mechanism(null_server.endpoint, dealer, kLongTimeout), ServerMechanism::Null);
  const HandshakeFailure no_detail{HandshakeFailure::Kind::NoDetail, 32};
  auto kind_of = [&](const std::string &endpoint, bool curve) {
    const auto settled = settle_failure(no_detail, endpoint, dealer, curve);
    return settled ? int(settled->kind) : -1;
  };
  EXPECT_EQ(kind_of(curve_server.endpoint, false), int(HandshakeFailure::Kind::MechanismMismatch));
  EXPECT_EQ(kind_of(null_server.endpoint, true), int(HandshakeFailure::Kind::MechanismMismatch));
  EXPECT_EQ(kind_of(curve_server.endpoint, true), int(HandshakeFailure::Kind::NoDetail)) << "the server key is wrong";
  EXPECT_EQ(kind_of(null_server.endpoint, false), -1) << "NULL both sides: a break for another reason, keep waiting";
  const HandshakeFailure auth{HandshakeFailure::Kind::Auth, 400};
  EXPECT_EQ(int(settle_failure(auth, "tcp://127.0.0.1:1", dealer, true)->kind), int(HandshakeFailure::Kind::Auth));
}

// Whichever way the race of a mismatch goes, every try gets the same message.
TEST_F(CurveHandshake, EveryMismatchGetsItsMessageWhicheverSideClosesFirst) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestServer curve_server(context_, zmq::socket_type::router, &server_keys_);
  TestServer null_server(context_, zmq::socket_type::router, nullptr);
  const CurveClient curve = client_of(server_keys_, client_keys_);
  for (int i = 0; i < 10; ++i) {
    auto reply = exchange(curve_server.endpoint, status_request_for_test(), kLongTimeout);
    EXPECT_NE(reply.message().find("requires a CURVE key"), std::string::npos)
        << "try " << i << ": " << reply.message();
    reply = exchange(null_server.endpoint, status_request_for_test(), kLongTimeout, &curve);
    EXPECT_NE(reply.message().find("does not use CURVE"), std::string::npos) << "try " << i << ": " << reply.message();
  }
}

TEST_F(CurveHandshake, AnUnknownKeyIsNamedAsNotAuthorised) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestServer server(context_, zmq::socket_type::router, &server_keys_);
  const CurveClient curve = client_of(server_keys_, stranger_keys_);
  auto reply = exchange(server.endpoint, status_request_for_test(), kLongTimeout, &curve);
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.message().find("polard at " + server.endpoint + " did not accept this key (public key " +
                                 stranger_keys_.public_z85.substr(0, 8) + "\u2026 of /keys/me.key_secret is not "
                                 "among its authorised keys)"),
            0u)
      << reply.message();
}

TEST_F(CurveHandshake, AWrongServerKeyIsNamed) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestServer server(context_, zmq::socket_type::router, &server_keys_);
  const CurveClient curve = client_of(stranger_keys_, client_keys_); // not this server's public key
  auto reply = exchange(server.endpoint, status_request_for_test(), kLongTimeout, &curve);
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.message().find("polard at " + server.endpoint + " broke off the CURVE handshake: the server key "
                                 "/keys/server.key (from --server-key) is probably not this polard's public key"),
            0u)
      << reply.message();
}

TEST_F(CurveHandshake, TheRightKeysGetTheReplyAndTheServerSeesTheClientKey) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestServer server(context_, zmq::socket_type::router, &server_keys_);
  // The server answers one request with its User-Id in daemon_version.
  std::thread answer([&] {
    zmq::pollitem_t item{server.socket.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, kLongTimeout) <= 0)
      return;
    std::vector<zmq::message_t> request;
    if (!zmq::recv_multipart(server.socket, std::back_inserter(request)) || request.size() != 3)
      return;
    polar::v1::Reply reply;
    const char *user_id = zmq_msg_gets(request[2].handle(), "User-Id");
    reply.mutable_status()->set_daemon_version(user_id ? user_id : "(no User-Id)");
    const std::string bytes = reply.SerializeAsString();
    std::array<zmq::const_buffer, 3> parts = {zmq::buffer(request[0].data(), request[0].size()),
                                              zmq::buffer(std::string_view()), zmq::buffer(bytes)};
    zmq::send_multipart(server.socket, parts);
  });
  const CurveClient curve = client_of(server_keys_, client_keys_);
  auto reply = exchange(server.endpoint, status_request_for_test(), kLongTimeout, &curve);
  answer.join();
  ASSERT_TRUE(reply.ok()) << reply.message();
  EXPECT_EQ(reply->reply.status().daemon_version(), client_keys_.public_z85);
}

TEST_F(CurveHandshake, PermissionDeniedSaysTheKeyWasNotAcceptedAndWhy) {
  polar::v1::Reply reply;
  reply.mutable_error()->set_code(polar::v1::ERROR_CODE_PERMISSION_DENIED);
  reply.mutable_error()->set_field("role");
  reply.mutable_error()->set_message("role read needed for snapshot; key 'alice-laptop' has role subscribe");
  EXPECT_EQ(refusal_text(reply, "snapshot", "tcp://10.0.0.1:5556"),
            "polarctl snapshot: polard at tcp://10.0.0.1:5556 did not accept this key (role read needed for "
            "snapshot; key 'alice-laptop' has role subscribe)");
  reply.mutable_error()->set_code(polar::v1::ERROR_CODE_BUSY);
  reply.mutable_error()->set_message("too many requests");
  EXPECT_EQ(refusal_text(reply, "status", "tcp://10.0.0.1:5556"),
            "polarctl status: polard refused: BUSY: too many requests");
}

// A PUB server sending [topic][FrameHeader] every 20 ms until destroyed.
class TestPublisher {
public:
  TestPublisher(zmq::context_t &context, const CurveKeyPair *server) : server_(context, zmq::socket_type::pub, server) {
    thread_ = std::thread([this] {
      polar::v1::FrameHeader header;
      for (std::uint64_t sequence = 1; !stop_; ++sequence) {
        header.set_sequence(sequence);
        const std::string bytes = header.SerializeAsString();
        std::array<zmq::const_buffer, 2> parts = {zmq::buffer(std::string_view("S1/polar")), zmq::buffer(bytes)};
        zmq::send_multipart(server_.socket, parts, zmq::send_flags::dontwait);
        std::this_thread::sleep_for(20ms);
      }
    });
  }
  ~TestPublisher() {
    stop_ = true;
    thread_.join();
  }
  TestPublisher(const TestPublisher &) = delete;
  TestPublisher &operator=(const TestPublisher &) = delete;
  const std::string &endpoint() const { return server_.endpoint; }

private:
  TestServer server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(CurveHandshake, SubscriberRefusalsAreReportedAndTheRightKeysReceive) {
  TestZapHandler zap(context_, {client_keys_.public_z85});
  TestPublisher publisher(context_, &server_keys_);
  {
    auto sub = FrameSubscriber::open(publisher.endpoint(), "S1/polar", 4);
    ASSERT_TRUE(sub.ok()) << sub.message();
    auto frame = (*sub)->next(kLongTimeout);
    ASSERT_FALSE(frame.ok());
    EXPECT_NE(frame.message().find("requires a CURVE key: pass --server-key and --client-key"), std::string::npos)
        << frame.message();
  }
  {
    const CurveClient curve = client_of(server_keys_, stranger_keys_);
    auto sub = FrameSubscriber::open(publisher.endpoint(), "S1/polar", 4, &curve);
    ASSERT_TRUE(sub.ok()) << sub.message();
    auto frame = (*sub)->next(kLongTimeout);
    ASSERT_FALSE(frame.ok());
    EXPECT_NE(frame.message().find("did not accept this key"), std::string::npos) << frame.message();
  }
  {
    const CurveClient curve = client_of(server_keys_, client_keys_);
    auto sub = FrameSubscriber::open(publisher.endpoint(), "S1/polar", 4, &curve);
    ASSERT_TRUE(sub.ok()) << sub.message();
    auto frame = (*sub)->next(kLongTimeout);
    ASSERT_TRUE(frame.ok()) << frame.message();
    EXPECT_GE(frame->header.sequence(), 1u);
  }
}

TEST_F(CurveHandshake, ACurveSubscriberOfANullPublisherIsToldToLeaveOutTheServerKey) {
  TestPublisher publisher(context_, nullptr);
  const CurveClient curve = client_of(server_keys_, client_keys_);
  for (int i = 0; i < 5; ++i) { // both ways of the mismatch race (handshake_probe.h)
    auto sub = FrameSubscriber::open(publisher.endpoint(), "S1/polar", 4, &curve);
    ASSERT_TRUE(sub.ok()) << sub.message();
    auto frame = (*sub)->next(kLongTimeout);
    ASSERT_FALSE(frame.ok());
    EXPECT_NE(frame.message().find("does not use CURVE: leave out --server-key"), std::string::npos)
        << "try " << i << ": " << frame.message();
  }
}

class CurveClientFiles : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polarctl-curve-client-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write_pair(const std::string &name) {
    const std::string prefix = (dir_ / name).string();
    auto s = polar::security::write_key_pair(prefix, new_pair(), false);
    EXPECT_TRUE(s.ok()) << s.message();
    return prefix;
  }
  fs::path dir_;
};

TEST_F(CurveClientFiles, LoadsBothFilesAndRefusesASecretOthersCanRead) {
  const std::string server = write_pair("server"), client = write_pair("client");
  KeyFiles files{server + ".key", "--server-key", client + ".key_secret", "--client-key"};
  auto curve = load_curve_client(files);
  ASSERT_TRUE(curve.ok()) << curve.message();
  EXPECT_EQ(curve->client.secret_z85.size(), 40u);
  EXPECT_NE(curve->server_public_z85, curve->client.public_z85);

  ASSERT_EQ(::chmod((client + ".key_secret").c_str(), 0644), 0);
  curve = load_curve_client(files);
  ASSERT_FALSE(curve.ok());
  EXPECT_NE(curve.message().find("client key (--client-key)"), std::string::npos) << curve.message();
  EXPECT_NE(curve.message().find("chmod 600"), std::string::npos) << curve.message();

  // The public file is no client key (no secret in it).
  files.client_key = client + ".key";
  ASSERT_FALSE(load_curve_client(files).ok());
  // A missing server key file is named with where its name came from.
  files = {(dir_ / "absent.key").string(), "/etc/polard/S.conf [security] server_secret_key", server + ".key_secret",
           "--client-key"};
  curve = load_curve_client(files);
  ASSERT_FALSE(curve.ok());
  EXPECT_NE(curve.message().find("server key (/etc/polard/S.conf [security] server_secret_key)"), std::string::npos)
      << curve.message();
  EXPECT_NE(curve.message().find("absent.key"), std::string::npos) << curve.message();
}

TEST_F(CurveClientFiles, AClientKeyEqualToTheServerKeyIsRefused) {
  const std::string server = write_pair("server");
  auto curve = load_curve_client({server + ".key", "--server-key", server + ".key_secret", "--client-key"});
  ASSERT_FALSE(curve.ok());
  EXPECT_NE(curve.message().find("the same public key as the server key"), std::string::npos) << curve.message();
}

} // namespace
} // namespace polarctl
