// The synchronised capture (client/synchronised_snapshot.h) against stand-in daemons in this
// process: ZeroMQ ROUTER sockets that answer a TriggerRequest as polard does (at at_host_ns, a
// SnapshotReply whose header.trigger names it, three small planes), refuse, or are not there.
// What polard itself does is tests/integration/polarctl_trigger_test.cpp's; this is polarctl's
// side: the waits run concurrently, every daemon gets the same trigger, misses are named in
// order, hostile serials stay inside DIR, and a run that cannot write leaves no manifest.
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "synchronised_snapshot.h"
#include "trigger_time.h"

namespace polarctl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// One stand-in polard on tcp://127.0.0.1:* until destroyed.
class StandInDaemon {
public:
  // `refusal`: ERROR_CODE_UNSPECIFIED answers with the frame, `delay` after at_host_ns.
  StandInDaemon(std::string serial, std::chrono::milliseconds delay,
                polar::v1::ErrorCode refusal = polar::v1::ERROR_CODE_UNSPECIFIED)
      : serial_(std::move(serial)), delay_(delay), refusal_(refusal), socket_(context_, zmq::socket_type::router) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.bind("tcp://127.0.0.1:*");
    endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] { serve(); });
  }
  ~StandInDaemon() {
    stop_ = true;
    thread_.join();
  }
  const std::string &endpoint() const { return endpoint_; }
  std::vector<polar::v1::TriggerRequest> triggers() {
    std::lock_guard lock(mutex_);
    return triggers_;
  }

private:
  void serve() {
    std::uint64_t frame = 40;
    while (!stop_) {
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, 50ms);
      std::vector<zmq::message_t> parts;
      if (!(item.revents & ZMQ_POLLIN) || !zmq::recv_multipart(socket_, std::back_inserter(parts)) || parts.size() != 3)
        continue;
      polar::v1::Request request;
      request.ParseFromArray(parts[2].data(), int(parts[2].size()));
      polar::v1::Reply reply;
      reply.set_request_id(request.request_id());
      std::vector<std::vector<float>> planes;
      if (request.has_status()) {
        reply.mutable_status()->mutable_camera()->set_serial(serial_);
      } else if (request.has_trigger() && refusal_ != polar::v1::ERROR_CODE_UNSPECIFIED) {
        reply.mutable_error()->set_code(refusal_);
        reply.mutable_error()->set_message("stand-in refuses");
      } else if (request.has_trigger()) {
        const auto &t = request.trigger();
        {
          std::lock_guard lock(mutex_);
          triggers_.push_back(t);
        }
        while (realtime_ns() < t.at_host_ns())
          std::this_thread::sleep_for(1ms);
        const std::uint64_t issued = realtime_ns();
        std::this_thread::sleep_for(delay_);
        auto *h = reply.mutable_snapshot()->mutable_header();
        h->set_camera_serial(serial_);
        h->set_frame_id(++frame);
        h->set_timestamp_ns(issued + 100);
        h->set_host_timestamp_ns(realtime_ns());
        h->mutable_trigger()->set_trigger_id(t.trigger_id());
        h->mutable_trigger()->set_scheduled_ns(t.at_host_ns());
        h->mutable_trigger()->set_issued_ns(issued);
        h->mutable_trigger()->set_acknowledged_ns(issued + 500'000);
        h->mutable_roi()->set_width(4);
        h->mutable_roi()->set_height(4);
        for (auto kind : {polar::v1::PLANE_KIND_INTENSITY, polar::v1::PLANE_KIND_AOLP, polar::v1::PLANE_KIND_DOLP}) {
          auto *d = h->add_planes();
          d->set_kind(kind);
          d->set_dtype(polar::v1::PLANE_DTYPE_F32);
          d->set_width(4);
          d->set_height(4);
          planes.emplace_back(16, 0.25f);
        }
      }
      std::string bytes;
      reply.SerializeToString(&bytes);
      socket_.send(parts[0], zmq::send_flags::sndmore);
      socket_.send(zmq::message_t(), zmq::send_flags::sndmore);
      socket_.send(zmq::buffer(bytes), planes.empty() ? zmq::send_flags::none : zmq::send_flags::sndmore);
      for (std::size_t i = 0; i < planes.size(); ++i)
        socket_.send(zmq::buffer(planes[i].data(), planes[i].size() * sizeof(float)),
                     i + 1 == planes.size() ? zmq::send_flags::none : zmq::send_flags::sndmore);
    }
  }

  std::string serial_;
  std::chrono::milliseconds delay_;
  polar::v1::ErrorCode refusal_;
  zmq::context_t context_;
  zmq::socket_t socket_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<polar::v1::TriggerRequest> triggers_;
  std::thread thread_;
};

DaemonTarget target_at(const std::string &endpoint) {
  DaemonTarget t;
  t.control_endpoint = endpoint;
  t.timeout = 3000ms;
  return t;
}

std::string read_text(const fs::path &path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A loopback endpoint nothing listens at (a port bound, then given back).
std::string closed_endpoint() {
  zmq::context_t context;
  zmq::socket_t socket(context, zmq::socket_type::router);
  socket.bind("tcp://127.0.0.1:*");
  return socket.get(zmq::sockopt::last_endpoint);
}

class SynchronisedSnapshotTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-sync-test-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SynchronisedSnapshotTest, OneTriggerForAllAndTheWaitsRunConcurrently) {
  // Each reply comes 700 ms after at_host_ns: waited for one after another, three would take
  // 2.1 s beyond the margin.
  StandInDaemon a("A", 700ms), b("B", 700ms), c("C", 700ms);
  TriggerSettings settings;
  settings.trigger_id = 4242;
  const auto start = std::chrono::steady_clock::now();
  const int status = synchronised_snapshot({target_at(a.endpoint()), target_at(b.endpoint()), target_at(c.endpoint())},
                                           settings, 200ms, dir_.string());
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(status, 0);
  EXPECT_LT(elapsed, 1700ms) << "the daemons' replies were waited for one after another";
  std::uint64_t at = 0;
  for (auto *d : {&a, &b, &c}) {
    const auto triggers = d->triggers();
    ASSERT_EQ(triggers.size(), 1u);
    EXPECT_EQ(triggers[0].trigger_id(), 4242u);
    EXPECT_FALSE(triggers[0].header_only());
    if (at == 0)
      at = triggers[0].at_host_ns();
    EXPECT_EQ(triggers[0].at_host_ns(), at) << "one at_host_ns for all";
  }
  const std::string manifest = read_text(dir_ / "manifest.json");
  EXPECT_NE(manifest.find("\"at_host_ns\": " + std::to_string(at) + ","), std::string::npos) << manifest;
  EXPECT_NE(manifest.find("\"missed\": []"), std::string::npos) << manifest;
  for (const char *serial : {"A", "B", "C"}) {
    EXPECT_TRUE(fs::exists(dir_ / serial / "intensity.tiff")) << serial;
    EXPECT_TRUE(fs::exists(dir_ / serial / "metadata.json")) << serial;
  }
  for (const auto &e : fs::recursive_directory_iterator(dir_))
    EXPECT_NE(e.path().extension(), ".tmp") << "a staged file left behind: " << e.path();
}

TEST_F(SynchronisedSnapshotTest, MissesAreNamedInOrderAndTheOthersWritten) {
  StandInDaemon ok("OK1", 0ms), refuses("TIMED1", 0ms, polar::v1::ERROR_CODE_TIMEOUT);
  const std::string nobody = closed_endpoint();
  DaemonTarget by_serial = target_at(closed_endpoint());
  by_serial.serial = "NAMED7";
  TriggerSettings settings;
  settings.trigger_id = 9;
  const int status = synchronised_snapshot(
      {target_at(nobody), target_at(ok.endpoint()), target_at(refuses.endpoint()), by_serial}, settings, 100ms,
      dir_.string());
  EXPECT_EQ(status, 1) << "partial";
  EXPECT_TRUE(fs::exists(dir_ / "OK1" / "intensity.tiff"));
  EXPECT_FALSE(fs::exists(dir_ / "TIMED1"));
  const std::string manifest = read_text(dir_ / "manifest.json");
  const auto first = manifest.find("{\"camera\": \"" + nobody + "\""); // by endpoint: nothing to ask
  const auto second = manifest.find("{\"camera\": \"TIMED1\"");          // by the serial its status gives
  const auto third = manifest.find("{\"camera\": \"NAMED7\"");           // by --serial
  ASSERT_NE(first, std::string::npos) << manifest;
  ASSERT_NE(second, std::string::npos) << manifest;
  ASSERT_NE(third, std::string::npos) << manifest;
  EXPECT_LT(first, second) << "missed in the order the daemons were given:\n" << manifest;
  EXPECT_LT(second, third) << manifest;
  EXPECT_NE(manifest.find("polard refused: TIMEOUT: stand-in refuses"), std::string::npos) << manifest;
  EXPECT_NE(manifest.find("nothing listens at " + nobody), std::string::npos) << manifest;
}

TEST_F(SynchronisedSnapshotTest, HostileSerialsStayInsideDir) {
  StandInDaemon a("../../escaped", 0ms), b("../../escaped", 0ms), c("/abs", 0ms);
  TriggerSettings settings;
  settings.trigger_id = 1;
  EXPECT_EQ(synchronised_snapshot({target_at(a.endpoint()), target_at(b.endpoint()), target_at(c.endpoint())},
                                  settings, 100ms, (dir_ / "out").string()),
            0);
  EXPECT_FALSE(fs::exists(dir_ / "escaped"));
  EXPECT_FALSE(fs::exists("/abs"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "_._.._escaped" / "intensity.tiff"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "_._.._escaped-2" / "intensity.tiff"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "_abs" / "intensity.tiff"));
  const std::string manifest = read_text(dir_ / "out" / "manifest.json");
  EXPECT_NE(manifest.find("\"serial\": \"../../escaped\", "), std::string::npos) << "the serial as the camera says it";
}

TEST_F(SynchronisedSnapshotTest, ARunThatCannotWriteLeavesNoManifest) {
  StandInDaemon a("A", 0ms), b("B", 0ms);
  fs::create_directories(dir_);
  std::ofstream(dir_ / "A") << "a file where camera A's folder would go";
  TriggerSettings settings;
  settings.trigger_id = 2;
  EXPECT_EQ(synchronised_snapshot({target_at(a.endpoint()), target_at(b.endpoint())}, settings, 100ms, dir_.string()),
            1);
  EXPECT_FALSE(fs::exists(dir_ / "manifest.json"));
  EXPECT_FALSE(fs::exists(dir_ / "B" / "intensity.tiff")) << "no camera's files appear before all were staged";
}

} // namespace
} // namespace polarctl
