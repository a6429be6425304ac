// ControlServer with CURVE (ControlServerOptions::security) and the real ZAP authenticator,
// over tcp://127.0.0.1:*: a request its key's role does not allow is answered
// PERMISSION_DENIED without the handler ever being called (so never touching the camera),
// an allowed one reaches it, a key removed with replace_keys is refused at its next
// request on the connection it already has, and every refusal is counted.
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "control/control_server.h"
#include "security/zap_authenticator.h"
#include "zmq_receive.h"

namespace {

using namespace polar;
using namespace polar::control;
using namespace std::chrono_literals;
using security::Role;

// Counts every call; answers at once.
class CountingHandler : public ControlHandler {
public:
  std::atomic<int> calls{0};
  v1::StatusReply status() override {
    ++calls;
    return {};
  }
  void get_features(const v1::GetFeatureRequest &, Completion<v1::GetFeatureReply> done) override {
    ++calls;
    done(v1::GetFeatureReply());
  }
  void set_feature(const v1::SetFeatureRequest &, Completion<v1::SetFeatureReply> done) override {
    ++calls;
    done(v1::SetFeatureReply());
  }
  void reload_config(const v1::ReloadConfigRequest &, Completion<v1::ReloadConfigReply> done) override {
    ++calls;
    done(v1::ReloadConfigReply());
  }
  void snapshot(Completion<SnapshotFrame> done) override {
    ++calls;
    done(ControlError{v1::ERROR_CODE_UNAVAILABLE, "no camera in this test", {}});
  }
  void start_recording(const v1::StartRecordingRequest &, Completion<v1::StartRecordingReply> done) override {
    ++calls;
    done(v1::StartRecordingReply());
  }
  void stop_recording(const v1::StopRecordingRequest &, Completion<v1::StopRecordingReply> done) override {
    ++calls;
    done(v1::StopRecordingReply());
  }
};

security::CurveKeyPair keys() {
  char pub[41] = {}, sec[41] = {};
  EXPECT_EQ(zmq_curve_keypair(pub, sec), 0);
  return {pub, sec};
}

class ControlServerRolesTest : public ::testing::Test {
protected:
  void SetUp() override {
    server_keys_ = keys();
    for (const char *name : {"sub", "reader", "admin"})
      clients_[name] = keys();
    auto zap = security::ZapAuthenticator::start(ctx_, table({{"sub", Role::Subscribe}, {"reader", Role::Read},
                                                              {"admin", Role::Control}}));
    ASSERT_TRUE(zap.ok()) << zap.message();
    zap_ = std::move(*zap);
    ControlConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    ControlServerOptions options;
    options.security = ControlSecurity{server_keys_, zap_.get()};
    auto server = ControlServer::start(ctx_, config, handler_, options);
    ASSERT_TRUE(server.ok()) << server.message();
    server_ = std::move(*server);
  }

  security::AuthorizedKeys table(const std::vector<std::pair<std::string, Role>> &entries) {
    security::AuthorizedKeys t;
    for (const auto &[name, role] : entries)
      EXPECT_TRUE(t.add({clients_.at(name).public_z85, role, name, "test"}).ok());
    return t;
  }

  zmq::socket_t dealer(const std::string &name) {
    zmq::socket_t s(ctx_, zmq::socket_type::dealer);
    s.set(zmq::sockopt::linger, 0);
    s.set(zmq::sockopt::curve_serverkey, server_keys_.public_z85);
    s.set(zmq::sockopt::curve_publickey, clients_.at(name).public_z85);
    s.set(zmq::sockopt::curve_secretkey, clients_.at(name).secret_z85);
    s.connect(server_->endpoint());
    return s;
  }

  static std::optional<v1::Reply> ask(zmq::socket_t &s, const v1::Request &request) {
    const std::string bytes = request.SerializeAsString();
    s.send(zmq::buffer(std::string_view()), zmq::send_flags::sndmore);
    s.send(zmq::buffer(bytes), zmq::send_flags::none);
    auto parts = test::receive(s, 3s);
    v1::Reply r;
    if (!parts || parts->size() < 2 || !r.ParseFromArray((*parts)[1].data(), int((*parts)[1].size())))
      return std::nullopt;
    return r;
  }

  static v1::Request request(int kind) {
    v1::Request r;
    r.set_request_id(std::uint64_t(kind) + 1);
    switch (kind) {
    case 0: r.mutable_status(); break;
    case 1: r.mutable_snapshot(); break;
    case 2: r.mutable_get_feature()->add_names("ExposureTime"); break;
    case 3:
      r.mutable_set_feature()->set_name("ExposureTime");
      r.mutable_set_feature()->mutable_value()->set_float_value(1000.0);
      break;
    case 5: r.mutable_start_recording()->set_name("run.h5"); break;
    case 6: r.mutable_stop_recording(); break;
    default: r.mutable_reload_config(); break;
    }
    return r;
  }

  // Declared so that the server goes before the authenticator, and both before the context.
  zmq::context_t ctx_;
  security::CurveKeyPair server_keys_;
  std::map<std::string, security::CurveKeyPair> clients_;
  CountingHandler handler_;
  std::unique_ptr<security::ZapAuthenticator> zap_;
  std::unique_ptr<ControlServer> server_;
};

TEST_F(ControlServerRolesTest, RefusalsNeverReachTheHandlerAndAreCounted) {
  struct Case {
    std::string key;
    int kind;
    bool allowed;
  } cases[] = {
      {"sub", 0, false},    {"sub", 1, false},    {"sub", 2, false},    {"sub", 3, false},   {"sub", 4, false},
      {"reader", 0, true},  {"reader", 1, true},  {"reader", 2, true},  {"reader", 3, false}, {"reader", 4, false},
      {"admin", 0, true},   {"admin", 1, true},   {"admin", 2, true},   {"admin", 3, true},  {"admin", 4, true},
      // Recordings write files on polard's disk: control only.
      {"sub", 5, false},    {"sub", 6, false},    {"reader", 5, false}, {"reader", 6, false},
      {"admin", 5, true},   {"admin", 6, true},
  };
  int allowed = 0, denied = 0;
  for (const auto &c : cases) {
    SCOPED_TRACE(c.key + " kind " + std::to_string(c.kind));
    zmq::socket_t s = dealer(c.key);
    const int before = handler_.calls.load();
    auto r = ask(s, request(c.kind));
    ASSERT_TRUE(r.has_value()) << "no reply";
    EXPECT_EQ(r->request_id(), std::uint64_t(c.kind) + 1);
    if (c.allowed) {
      ++allowed;
      EXPECT_FALSE(r->has_error() && r->error().code() == v1::ERROR_CODE_PERMISSION_DENIED) << r->DebugString();
      EXPECT_EQ(handler_.calls.load(), before + 1);
    } else {
      ++denied;
      ASSERT_TRUE(r->has_error()) << r->DebugString();
      EXPECT_EQ(r->error().code(), v1::ERROR_CODE_PERMISSION_DENIED);
      EXPECT_NE(r->error().message().find("key '" + c.key + "' has role"), std::string::npos) << r->error().message();
      EXPECT_EQ(handler_.calls.load(), before) << "a refused request reached the handler";
    }
  }
  EXPECT_EQ(handler_.calls.load(), allowed);
  EXPECT_EQ(zap_->counters().requests_denied, std::uint64_t(denied));
}

TEST_F(ControlServerRolesTest, AKeyRemovedFromTheTableIsRefusedOnItsOpenConnection) {
  zmq::socket_t reader = dealer("reader");
  auto first = ask(reader, request(0));
  ASSERT_TRUE(first && first->has_status()) << (first ? first->DebugString() : "no reply");
  zap_->replace_keys(table({{"admin", Role::Control}}));
  auto second = ask(reader, request(0));
  ASSERT_TRUE(second && second->has_error()) << (second ? second->DebugString() : "no reply");
  EXPECT_EQ(second->error().code(), v1::ERROR_CODE_PERMISSION_DENIED);
  EXPECT_EQ(second->error().message(), "role read needed for status; key " +
                                           clients_.at("reader").public_z85.substr(0, 8) +
                                           "\u2026 is no longer authorised");
  EXPECT_EQ(handler_.calls.load(), 1);
  // A new connection with that key is not let in at all.
  zmq::socket_t again = dealer("reader");
  EXPECT_FALSE(ask(again, request(0)).has_value());
  EXPECT_GE(zap_->counters().control_denied, 1u);
}

} // namespace
