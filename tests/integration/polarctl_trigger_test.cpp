// polarctl trigger and the synchronised snapshot (polarctl snapshot --trigger with several
// daemons) against real polard processes, each with its own polar-fake-camera, as a user runs
// them. The cameras serve GigE Vision on 127.0.0.2, .3 and .4, one UDP port 3956 each, so the
// test runs in a private network namespace of its own (tests/support/private_network.h) where
// it may add those addresses to lo; skipped where it cannot (trigger_cameras_fixture.h). Small
// frames (64x48 Mono8), so that every reply (six planes) is small and quick on a loaded machine.
#include <chrono>
#include <csignal>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <zmq.hpp>

#include "received_frame.h"
#include "trigger_cameras_fixture.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace test::trigger_cameras;

// How far apart the daemons may fire for one trigger (trigger.issued_ns, issued_spread_ns in
// the manifest): each polard sleeps until the same at_host_ns on this host's one clock, so what
// spreads them is the scheduler waking three processes on 2 shared cores. Measured on the 2-core
// build machine: median 0.11 ms, at most 1.2 ms over 40 captures (docs/timing.md, "Triggers and
// synchronised capture"); the bound leaves room for a descheduled daemon.
constexpr std::uint64_t kIssuedSpreadBoundNs = 25'000'000;
// How far apart the exposures may start and the frames arrive (timestamp_spread and
// arrival_spread_ns: the fake cameras stamp host time). This adds each command's way through
// polard's camera worker to its fake camera. Measured on the 2-core build machine, otherwise
// idle, in 7 runs of this test: exposures 0.15-1.3 ms apart, arrivals 0.17-5.1 ms (docs/timing.md).
// The bound leaves room for a loaded CI machine descheduling one of the six processes.
constexpr std::uint64_t kArrivalSpreadBoundNs = 100'000'000;

class PolarctlTriggerTest : public TriggerCamerasTest {
protected:
  PolarctlTriggerTest() : TriggerCamerasTest("polarctl-trigger-test") {}

  std::vector<std::string> capture_args(const fs::path &out, std::size_t cameras) {
    std::vector<std::string> args = {"snapshot", "--trigger", "--id", "4242", "-o", out.string()};
    for (std::size_t i = 0; i < cameras; ++i) {
      args.push_back("--endpoint");
      args.push_back(daemons_[i].control);
    }
    return args;
  }
};

// "trigger ID -> frame N (...)": N.
std::optional<std::uint64_t> frame_of(const std::string &out) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(R"(^trigger ([0-9]+) -> frame ([0-9]+) \(camera )")))
    return std::nullopt;
  return std::stoull(m[2]);
}

TEST_F(PolarctlTriggerTest, TriggerPrintsTheFrameItProducedAndFreeRunningIsRefused) {
  Daemon &software = add_camera("S", "127.0.0.2", "software");
  Daemon &free_running = add_camera("F", "127.0.0.3", "free");
  ASSERT_FALSE(HasFailure());
  ASSERT_NO_FATAL_FAILURE(start_daemons());
  auto first = first_trigger(software);
  ASSERT_EQ(first.exit_code, 0) << first.out << "\npolard:\n" << software.polard->output();

  // The frames a trigger produced also go to subscribers: the same frame id. (The context is made
  // here, after the suite entered its network namespace: its I/O threads must be in it.)
  zmq::context_t context(1);
  zmq::socket_t sub(context, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 3000);
  sub.set(zmq::sockopt::subscribe, software.serial + "/polar");
  sub.connect(software.publish);
  std::this_thread::sleep_for(300ms); // the subscription reaches polard before the first trigger

  std::vector<std::uint64_t> frames;
  for (int i = 0; i < 5; ++i) {
    const std::vector<std::string> args = {"trigger", "--endpoint", software.control, "--id", std::to_string(100 + i)};
    auto r = polarctl(args);
    ASSERT_EQ(r.exit_code, 0) << joined(args) << ":\n" << r.out;
    EXPECT_EQ(r.out.rfind("trigger " + std::to_string(100 + i) + " -> frame ", 0), 0u) << r.out;
    EXPECT_NE(r.out.find("(camera " + software.serial + ", timestamp "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" ms)"), std::string::npos) << r.out;
    auto frame = frame_of(r.out);
    ASSERT_TRUE(frame) << r.out;
    frames.push_back(*frame);
    auto published = test::receive_frame(sub);
    ASSERT_TRUE(published) << "trigger " << 100 + i << ": nothing published";
    EXPECT_EQ(published->header.frame_id(), *frame) << "the published frame is the one polarctl printed";
  }
  for (std::size_t i = 1; i < frames.size(); ++i)
    EXPECT_GT(frames[i], frames[i - 1]) << "frame ids of successive triggers";

  // --json: one object, the same frame numbering; --at in the near future.
  auto json = polarctl({"trigger", "--endpoint", software.control, "--json", "--at", "+0.2", "--id", "77"});
  ASSERT_EQ(json.exit_code, 0) << json.out;
  google::protobuf::Struct object;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &object).ok()) << json.out;
  EXPECT_EQ(object.fields().at("trigger_id").number_value(), 77);
  EXPECT_GT(object.fields().at("frame_id").number_value(), double(frames.back()));
  EXPECT_EQ(object.fields().at("camera_serial").string_value(), software.serial);
  const auto scheduled = json_integer(json.out, "scheduled_ns"), issued = json_integer(json.out, "issued_ns");
  ASSERT_TRUE(scheduled && issued) << json.out;
  EXPECT_GT(*scheduled, 0u) << json.out;
  EXPECT_GE(*issued + 1'000'000, *scheduled) << "polard fired before --at:\n" << json.out;

  // status: the trigger line counts them.
  auto status = polarctl({"status", "--endpoint", software.control});
  ASSERT_EQ(status.exit_code, 0) << status.out;
  EXPECT_NE(status.out.find("trigger     software"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find(" answered, 0 missed, last frame "), std::string::npos) << status.out;

  // A free-running camera has no software trigger: polard refuses, polarctl says why, exit 1.
  auto refused = polarctl({"trigger", "--endpoint", free_running.control});
  EXPECT_EQ(refused.exit_code, 1) << refused.out;
  EXPECT_NE(refused.out.find("FAILED_PRECONDITION"), std::string::npos) << refused.out;
  auto free_status = polarctl({"status", "--endpoint", free_running.control});
  EXPECT_NE(free_status.out.find("trigger     free"), std::string::npos) << free_status.out;

  // Usage errors: exit 2, nothing sent.
  for (const auto &bad : std::vector<std::vector<std::string>>{{"--at", "+11"}, {"--at", "soon"}, {"--id", "0"}}) {
    std::vector<std::string> args = {"trigger", "--endpoint", software.control};
    args.insert(args.end(), bad.begin(), bad.end());
    EXPECT_EQ(polarctl(args).exit_code, 2) << joined(args);
  }
  EXPECT_TRUE(software.polard->running()) << software.polard->output();
}

TEST_F(PolarctlTriggerTest, SynchronisedSnapshotOfThreeCamerasAndOneMissing) {
  ASSERT_NO_FATAL_FAILURE(start_three_triggered_cameras(/*ptp=*/true));

  for (std::size_t cameras : {2u, 3u}) {
    const fs::path out = dir_ / ("capture" + std::to_string(cameras));
    const auto args = capture_args(out, cameras);
    auto r = polarctl(args);
    ASSERT_EQ(r.exit_code, 0) << joined(args) << ":\n" << r.out;
    const std::string manifest = read_text(out / "manifest.json");
    google::protobuf::Struct parsed;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(manifest, &parsed).ok()) << manifest;
    EXPECT_EQ(json_integer(manifest, "trigger_id"), 4242u) << manifest;
    const auto &list = parsed.fields().at("cameras").list_value().values();
    ASSERT_EQ(std::size_t(list.size()), cameras) << manifest;
    EXPECT_EQ(parsed.fields().at("missed").list_value().values_size(), 0) << manifest;
    std::set<std::string> serials;
    for (const auto &c : list) {
      const auto &f = c.struct_value().fields();
      serials.insert(f.at("serial").string_value());
      EXPECT_EQ(f.at("trigger").struct_value().fields().at("trigger_id").number_value(), 4242) << manifest;
      const fs::path camera_dir = out / f.at("directory").string_value();
      for (const char *file : {"raw.png", "intensity.tiff", "metadata.json"})
        EXPECT_TRUE(fs::exists(camera_dir / file)) << camera_dir / file;
      const std::string meta = read_text(camera_dir / "metadata.json");
      const auto trigger_at = meta.find("\"trigger\"");
      EXPECT_TRUE(trigger_at != std::string::npos && meta.find("4242", trigger_at) != std::string::npos)
          << "metadata.json holds the header with its trigger:\n" << meta;
    }
    for (std::size_t i = 0; i < cameras; ++i)
      EXPECT_TRUE(serials.count(daemons_[i].serial)) << daemons_[i].serial << " not in\n" << manifest;
    const auto arrival = json_integer(manifest, "arrival_spread_ns");
    const auto issued = json_integer(manifest, "issued_spread_ns");
    ASSERT_TRUE(arrival && issued) << manifest;
    EXPECT_LT(*arrival, kArrivalSpreadBoundNs) << manifest;
    EXPECT_LT(*issued, kIssuedSpreadBoundNs) << manifest;
    const auto exposures = json_integer(manifest, "max_difference_ns"); // timestamp_spread
    ASSERT_TRUE(exposures) << manifest;
    // The cameras are PTP slaves: the spread is of their mapped timestamps (device_time).
    EXPECT_NE(manifest.find("\"basis\": \"device_time\""), std::string::npos) << manifest;
    EXPECT_LT(*exposures, kArrivalSpreadBoundNs) << manifest;
    std::cout << "[ spread   ] " << cameras << " cameras: issued " << double(*issued) / 1e6 << " ms, exposures "
              << (exposures ? double(*exposures) / 1e6 : -1.0) << " ms, arrivals " << double(*arrival) / 1e6
              << " ms apart\n";
    RecordProperty("arrival_spread_ns_" + std::to_string(cameras), std::to_string(*arrival));
    RecordProperty("issued_spread_ns_" + std::to_string(cameras), std::to_string(*issued));
  }

  // One daemon gone: the other two cameras' files, the missing one named, exit 1.
  Daemon &gone = daemons_[2];
  ASSERT_EQ(gone.polard->stop(SIGTERM, 10s), std::optional<int>(0)) << gone.polard->output();
  const fs::path out = dir_ / "partial";
  const auto args = capture_args(out, 3);
  auto r = polarctl(args);
  EXPECT_EQ(r.exit_code, 1) << joined(args) << ":\n" << r.out;
  EXPECT_NE(r.out.find("camera at " + gone.control + " missed trigger 4242"), std::string::npos)
      << r.out;
  const std::string manifest = read_text(out / "manifest.json");
  google::protobuf::Struct parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(manifest, &parsed).ok()) << manifest;
  const auto &missed = parsed.fields().at("missed").list_value().values();
  ASSERT_EQ(missed.size(), 1) << manifest;
  EXPECT_EQ(missed[0].struct_value().fields().at("endpoint").string_value(), gone.control);
  EXPECT_NE(missed[0].struct_value().fields().at("error").string_value().find("nothing listens"), std::string::npos)
      << manifest;
  EXPECT_EQ(parsed.fields().at("cameras").list_value().values_size(), 2) << manifest;
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_TRUE(fs::exists(out / daemons_[i].serial / "raw.png")) << daemons_[i].serial;
  EXPECT_FALSE(fs::exists(out / gone.serial));

  // Its camera gone while its polard runs: polard answers, and the camera is named by serial.
  // (Restart that polard without a camera: UNAVAILABLE.)
  gone.camera.reset();
  test::DaemonEndpoints endpoints;
  std::string error;
  gone.polard = test::start_polard((dir_ / (gone.serial + ".conf")).string(), endpoints, error);
  ASSERT_TRUE(gone.polard) << error;
  gone.control = endpoints.control;
  const fs::path out2 = dir_ / "no-camera";
  auto r2 = polarctl(capture_args(out2, 3));
  EXPECT_EQ(r2.exit_code, 1) << r2.out;
  EXPECT_NE(r2.out.find("camera " + gone.serial + " (" + gone.control + ") missed trigger 4242"), std::string::npos)
      << r2.out;
  EXPECT_NE(read_text(out2 / "manifest.json").find("\"camera\": \"" + gone.serial + "\""), std::string::npos);
  EXPECT_TRUE(fs::exists(out2 / daemons_[0].serial / "raw.png"));
}

TEST_F(PolarctlTriggerTest, SeveralDaemonsNeedTrigger) {
  // No daemon needed: the usage error comes first.
  auto r = polarctl({"snapshot", "--endpoint", "tcp://127.0.0.1:1", "--endpoint", "tcp://127.0.0.1:2", "-o",
                     (dir_ / "x").string()});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("add --trigger"), std::string::npos) << r.out;
  EXPECT_EQ(polarctl({"snapshot", "--at", "+1", "--endpoint", "tcp://127.0.0.1:1", "-o", "x"}).exit_code, 2);
  auto both = polarctl({"snapshot", "--trigger", "--at", "+1", "--sync-margin", "1", "--endpoint", "tcp://127.0.0.1:1",
                        "--endpoint", "tcp://127.0.0.1:2", "-o", (dir_ / "x").string()});
  EXPECT_EQ(both.exit_code, 2) << both.out;
  EXPECT_NE(both.out.find("not both"), std::string::npos) << both.out;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

} // namespace
} // namespace polar
