// polarctl's daemon commands (monitor, get, set, record, and their argument handling)
// against a real polard serving polar-fake-camera on loopback, as a user runs them.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <sys/mount.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

#include "../fake-camera/capture_settings.h"
#include "../fake-camera/frame_index.h"
#include "child_process.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "core/mosaic_io.h"
#include "core/pixel_format.h"
#include "core/quality_metrics.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;
using test::ChildProcess;
using test::CommandResult;

std::string unique_serial(const std::string &tag) { return test::unique_serial("PC", tag); }

std::string read_text(const fs::path &path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int count_lines_with(const std::string &text, const std::string &needle) {
  int n = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    n += line.find(needle) != std::string::npos;
  return n;
}

CommandResult polarctl(std::vector<std::string> args) {
  args.insert(args.begin(), binary("client/polarctl"));
  return test::run_command(args, 60s);
}

// Runs polarctl `args`, expecting exit status `exit_code` and each of `expected` in its output.
CommandResult expect_polarctl(const std::vector<std::string> &args, int exit_code,
                              const std::vector<std::string> &expected) {
  CommandResult r = polarctl(args);
  std::string command = "polarctl";
  for (const auto &a : args)
    command += " " + a;
  EXPECT_EQ(r.exit_code, exit_code) << command << ":\n" << r.out;
  for (const auto &text : expected)
    EXPECT_NE(r.out.find(text), std::string::npos) << command << ": no '" << text << "' in:\n" << r.out;
  return r;
}

// A loopback TCP port nothing listens on (bound, then closed again).
int closed_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr *>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr *>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(fd);
  return port;
}

class PolarctlDaemonTest : public test::LiveDaemonTest {
protected:
  PolarctlDaemonTest() : LiveDaemonTest("polarctl-test") {}

  // Starts polard for `serial` publishing `planes`; returns its control endpoint ("" on failure).
  std::string start_daemon(const std::string &serial, const std::string &planes) {
    const std::string config = write_config(serial, "", planes);
    test::DaemonEndpoints endpoints;
    std::string error;
    daemon_ = test::start_polard(config, endpoints, error);
    if (!daemon_) {
      ADD_FAILURE() << error;
      return {};
    }
    // Wait for frames to flow, so every command sees a streaming camera.
    EXPECT_TRUE(daemon_->wait_for_output("streaming", 30s)) << daemon_->output();
    return endpoints.control;
  }
};

TEST_F(PolarctlDaemonTest, MonitorGetAndSetTalkToTheDaemon) {
  const std::string serial = unique_serial("F");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial));
  const std::string control = start_daemon(serial, "intensity,aolp,dolp");
  ASSERT_FALSE(control.empty());

  auto monitor = polarctl({"monitor", "--endpoint", control, "--count", "2"});
  EXPECT_EQ(monitor.exit_code, 0) << monitor.out;
  EXPECT_EQ(count_lines_with(monitor.out, " fps in "), 2) << monitor.out;
  for (const char *field : {"STREAMING", "drops incomplete=", "queue_full=", "latency p50 ", " p99 ", "queue "})
    EXPECT_NE(monitor.out.find(field), std::string::npos) << field << " missing in:\n" << monitor.out;

  // --serial: the endpoint comes from DIR/SERIAL.conf through polard's config loader.
  const fs::path client_dir = dir_ / "client-config";
  fs::create_directories(client_dir);
  std::ofstream(client_dir / (serial + ".conf")) << "[camera]\nserial = " << serial << "\n[control]\nendpoint = "
                                                  << control << "\n";
  auto by_serial = polarctl({"monitor", "--serial", serial, "--config-dir", client_dir.string(), "--count", "1"});
  EXPECT_EQ(by_serial.exit_code, 0) << by_serial.out;
  EXPECT_EQ(count_lines_with(by_serial.out, " fps in "), 1) << by_serial.out;

  // Until Ctrl-C: SIGINT ends it cleanly with status 0.
  {
    ChildProcess running({binary("client/polarctl"), "monitor", "--endpoint", control, "--interval", "0.2"});
    EXPECT_TRUE(running.wait_for_output("STREAMING", 30s)) << running.output();
    EXPECT_EQ(running.stop(SIGINT, 10s), std::optional<int>(0)) << running.output();
  }

  expect_polarctl({"get", "--endpoint", control, "ExposureTime", "PixelFormat"}, 0,
                  {"ExposureTime = 10000 us", "PixelFormat = Mono12p"});
  expect_polarctl({"set", "--endpoint", control, "ExposureTime", "5000"}, 0, {"ExposureTime = 5000 us"});

  auto json = polarctl({"get", "--endpoint", control, "--json", "ExposureTime"});
  ASSERT_EQ(json.exit_code, 0) << json.out;
  v1::GetFeatureReply features;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &features).ok()) << json.out;
  ASSERT_EQ(features.features_size(), 1);
  EXPECT_EQ(features.features(0).name(), "ExposureTime");
  EXPECT_DOUBLE_EQ(features.features(0).value().float_value(), 5000.0) << "set did not take effect";
  EXPECT_EQ(features.features(0).unit(), "us");

  // Refusals: exit 1 with polard's own message, which names what is accepted.
  expect_polarctl({"set", "--endpoint", control, "ExposureTime", "-5"}, 1, {"INVALID_VALUE", "accepted"});
  expect_polarctl({"set", "--endpoint", control, "ExposureTime", "fast"}, 1, {"is a string"});
  expect_polarctl({"set", "--endpoint", control, "SelfDestruct", "1"}, 1, {"UNKNOWN_FEATURE", "SelfDestruct"});
  expect_polarctl({"get", "--endpoint", control, "ExposureTime", "Bogus"}, 1, {"Bogus"});

  // This stream has no raw plane: record says so and fails before writing anything.
  const fs::path out = dir_ / "no-raw";
  expect_polarctl({"record", "--endpoint", control, "-o", out.string(), "--frames", "1"}, 1,
                  {"no raw plane", "planes="});
  EXPECT_FALSE(fs::exists(out)) << "record wrote files for a stream it cannot record";
  EXPECT_TRUE(daemon_->running()) << daemon_->output();
}

// meta.json's "header" member: the FrameHeader as protobuf JSON, on its own line.
std::optional<v1::FrameHeader> header_of(const std::string &meta) {
  const std::string key = "\"header\": ";
  const auto at = meta.find(key);
  if (at == std::string::npos)
    return std::nullopt;
  const auto end = meta.find('\n', at);
  v1::FrameHeader h;
  if (!google::protobuf::util::JsonStringToMessage(meta.substr(at + key.size(), end - at - key.size()), &h).ok())
    return std::nullopt;
  return h;
}

// Sensor codes of a 12-bit mosaic in [0,1].
std::vector<int> codes12(const ImageF &m) {
  std::vector<int> out(m.size());
  for (std::size_t i = 0; i < m.size(); ++i)
    out[i] = int(std::lround(m.data()[i] * 4095.0f));
  return out;
}

TEST_F(PolarctlDaemonTest, RecordWritesTheCamerasRawMosaicsInTheTrainingLayout) {
  const std::string serial = unique_serial("R");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial));
  const std::string control = start_daemon(serial, "intensity,aolp,dolp,raw");
  ASSERT_FALSE(control.empty());

  const fs::path out = dir_ / "recording";
  auto record = polarctl({"record", "--endpoint", control, "-o", out.string(), "--frames", "3"});
  ASSERT_EQ(record.exit_code, 0) << record.out << "\npolard:\n" << daemon_->output();
  EXPECT_NE(record.out.find("recorded 3 frame(s) of " + serial + "/polar"), std::string::npos) << record.out;

  const std::string index = read_text(out / "index.json");
  EXPECT_NE(index.find("\"camera_serial\": \"" + serial + "\""), std::string::npos) << index;
  EXPECT_NE(index.find("\"complete\": true"), std::string::npos) << index;

  auto scene = scene::make_scene({.name = "spheres", .seed = 0});
  ASSERT_TRUE(scene.ok()) << scene.message();
  const auto format = find_pixel_format("Mono12p");
  ASSERT_TRUE(format.ok());
  std::uint64_t last_sequence = 0;
  for (const char *name : {"frame000001", "frame000002", "frame000003"}) {
    SCOPED_TRACE(name);
    const fs::path frame = out / name;
    EXPECT_NE(index.find(std::string("\"dir\": \"") + name + "\""), std::string::npos) << index;
    const std::string meta = read_text(frame / "meta.json");
    // What training/recorded.py reads: the significant bits and the phase as "dx,dy".
    EXPECT_NE(meta.find("\"bits\": 12,"), std::string::npos) << meta;
    EXPECT_NE(meta.find("\"phase\": \"0,0\""), std::string::npos) << meta;
    const auto header = header_of(meta);
    ASSERT_TRUE(header.has_value()) << meta;
    EXPECT_EQ(header->camera_serial(), serial);
    EXPECT_GT(header->sequence(), last_sequence);
    last_sequence = header->sequence();

    auto recorded = read_mosaic_file((frame / "mosaic.png").string(), {.bits = 12});
    ASSERT_TRUE(recorded.ok()) << recorded.message();
    ASSERT_EQ(recorded->width(), 320);
    ASSERT_EQ(recorded->height(), 256);

    // The fake camera's frame, recomputed bit for bit from its frame id and settings.
    const auto scene_index = fake_camera::first_index_for_frame_id(header->frame_id());
    ASSERT_TRUE(scene_index.has_value()) << header->frame_id();
    fake_camera::CaptureSettings settings;
    settings.region = scene::SensorRegion{int(header->roi().offset_x()), int(header->roi().offset_y()),
                                          int(header->roi().width()), int(header->roi().height())};
    settings.pixel_format = *fake_camera::pixel_format_code("Mono12p");
    settings.exposure_us = std::uint32_t(std::lround(header->exposure_us()));
    ImageF rendered, expected;
    ASSERT_TRUE(scene::render_frame(**scene, *scene_index, settings.region, settings.exposure(), rendered).ok());
    std::vector<std::uint8_t> bytes;
    encode_mosaic(**format, rendered, bytes);
    ASSERT_TRUE(decode_mosaic(**format, bytes, 320, 256, expected).ok());
    const auto got = codes12(*recorded), want = codes12(expected);
    std::size_t mismatches = 0, first = 0;
    for (std::size_t i = 0; i < want.size(); ++i)
      if (got[i] != want[i] && mismatches++ == 0)
        first = i;
    EXPECT_EQ(mismatches, 0u) << "first at x=" << first % 320 << " y=" << first / 320 << ": recorded " << got[first]
                              << ", the camera sent " << want[first] << " (frame id " << header->frame_id() << ")";
  }
  EXPECT_FALSE(fs::exists(out / "frame000004"));

  // An existing recording is never mixed with a new one.
  auto again = polarctl({"record", "--endpoint", control, "-o", out.string(), "--frames", "1"});
  EXPECT_EQ(again.exit_code, 1) << again.out;
  EXPECT_NE(again.out.find("not empty"), std::string::npos) << again.out;
}

// A snapshot that cannot be written whole leaves nothing that looks like one: a 600 KB tmpfs
// holds raw.png and the first plane (320 KB) but not the second.
TEST_F(PolarctlDaemonTest, ASnapshotOnAFullDiskLeavesNoSnapshotFile) {
  const fs::path mnt = dir_ / "tmpfs";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=600k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno) << ")";
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string serial = unique_serial("F");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial));
  const std::string control = start_daemon(serial, "intensity,aolp,dolp");
  ASSERT_FALSE(control.empty());
  std::ofstream(mnt / "before.txt") << "x";
  auto snap = polarctl({"snapshot", "--endpoint", control, "-o", mnt.string()});
  EXPECT_EQ(snap.exit_code, 1) << snap.out;
  EXPECT_NE(snap.out.find("No space left on device"), std::string::npos) << snap.out;
  std::vector<std::string> left;
  for (const auto &e : fs::directory_iterator(mnt))
    left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"before.txt"}) << "a failed snapshot left files behind";
}

// status (table and --json) and snapshot as a user runs them: the snapshot's float TIFFs
// hold the frame's planes (held to ground truth recomputed from its frame id), raw.png the
// 16-bit sensor codes, the previews decode, metadata.json is the frame header.
TEST_F(PolarctlDaemonTest, StatusAndSnapshotFilesHoldTheFrame) {
  const std::string serial = unique_serial("N");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial));
  const std::string control = start_daemon(serial, "intensity,aolp,dolp");
  ASSERT_FALSE(control.empty());

  auto table = polarctl({"status", "--endpoint", control});
  ASSERT_EQ(table.exit_code, 0) << table.out;
  for (const std::string &field : std::vector<std::string>{serial, "STREAMING", "fps in", "bilinear"})
    EXPECT_NE(table.out.find(field), std::string::npos) << field << " missing in:\n" << table.out;
  auto json = polarctl({"status", "--endpoint", control, "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.out;
  v1::StatusReply status;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &status).ok()) << json.out;
  EXPECT_EQ(status.state(), v1::CAMERA_STATE_STREAMING);
  EXPECT_EQ(status.camera().serial(), serial);

  const fs::path out = dir_ / "snap";
  auto snap = polarctl({"snapshot", "--endpoint", control, "-o", out.string()});
  ASSERT_EQ(snap.exit_code, 0) << snap.out << "\npolard:\n" << daemon_->output();
  v1::FrameHeader header;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(read_text(out / "metadata.json"), &header).ok());
  EXPECT_EQ(header.camera_serial(), serial);
  EXPECT_NE(snap.out.find("snapshot of frame " + std::to_string(header.frame_id())), std::string::npos) << snap.out;

  auto scene = scene::make_scene({.name = "spheres", .seed = 0});
  ASSERT_TRUE(scene.ok()) << scene.message();
  const auto index = fake_camera::first_index_for_frame_id(header.frame_id());
  ASSERT_TRUE(index.has_value()) << header.frame_id();
  const scene::SensorRegion region{int(header.roi().offset_x()), int(header.roi().offset_y()), 320, 256};
  scene::Truth truth;
  ASSERT_TRUE(scene::render_truth(**scene, *index, region, truth).ok());
  auto s0 = read_float_tiff((out / "intensity.tiff").string());
  auto aolp = read_float_tiff((out / "aolp.tiff").string());
  auto dolp = read_float_tiff((out / "dolp.tiff").string());
  for (auto *p : {&s0, &aolp, &dolp})
    ASSERT_TRUE(p->ok()) << p->message();
  for (const char *extra : {"s1.tiff", "s2.tiff"})
    EXPECT_TRUE(fs::exists(out / extra)) << extra << ": a snapshot holds every plane";
  QualityOptions o;
  o.border = 6;
  auto q = measure_quality(*s0, *aolp, *dolp, truth.s0, truth.aolp, truth.dolp, o);
  ASSERT_TRUE(q.ok()) << q.message();
  // Bilinear on this scene: ~33 dB, ~4 degrees; a wrong plane, unit or frame is far off.
  EXPECT_GT(q->s0_psnr_db, 28.0);
  EXPECT_LT(q->aolp_mae_deg_masked, 8.0);

  // raw.png: the camera's 12-bit codes, the frame recomputed from its id and exposure.
  auto raw = read_mosaic_file((out / "raw.png").string(), {.bits = 12});
  ASSERT_TRUE(raw.ok()) << raw.message();
  fake_camera::CaptureSettings settings;
  settings.region = region;
  settings.pixel_format = *fake_camera::pixel_format_code("Mono12p");
  settings.exposure_us = std::uint32_t(std::lround(header.exposure_us()));
  ImageF rendered, expected;
  ASSERT_TRUE(scene::render_frame(**scene, *index, region, settings.exposure(), rendered).ok());
  const auto format = find_pixel_format("Mono12p");
  ASSERT_TRUE(format.ok());
  std::vector<std::uint8_t> bytes;
  encode_mosaic(**format, rendered, bytes);
  ASSERT_TRUE(decode_mosaic(**format, bytes, 320, 256, expected).ok());
  EXPECT_EQ(codes12(*raw), codes12(expected)) << "raw.png differs from the frame the camera sent";

  for (const char *png : {"intensity.png", "aolp.png", "dolp.png", "composite.png"}) {
    const cv::Mat m = cv::imread((out / png).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(m.empty()) << png << " does not decode";
    EXPECT_EQ(m.cols, 320) << png;
    EXPECT_EQ(m.rows, 256) << png;
    EXPECT_EQ(m.depth(), CV_8U) << png;
  }
}

TEST(PolarctlArgumentsTest, BadArgumentsAreUsageErrorsThatSayWhatIsWrong) {
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  } cases[] = {
      {{"monitor"}, "--endpoint tcp://HOST:PORT or --serial SERIAL"},
      {{"monitor", "--endpoint", "tcp://127.0.0.1:1", "--count", "-1"}, "--count '-1'"},
      {{"monitor", "--endpoint", "tcp://127.0.0.1:1", "--interval", "0"}, "--interval '0'"},
      {{"monitor", "--endpoint", "tcp://127.0.0.1:1", "--bogus"}, "unknown option --bogus"},
      {{"monitor", "--endpoint", "tcp://127.0.0.1:1", "--serial", "X"}, "not both"},
      {{"get", "--endpoint", "tcp://127.0.0.1:1"}, "feature NAME"},
      {{"get", "--endpoint"}, "--endpoint needs a value"},
      {{"set", "--endpoint", "tcp://127.0.0.1:1", "ExposureTime"}, "NAME and VALUE"},
      {{"set", "--endpoint", "tcp://127.0.0.1:1", "--type", "complex", "Gain", "1"}, "--type 'complex'"},
      {{"set", "--endpoint", "tcp://127.0.0.1:1", "--type", "int", "Gain", "1.5"}, "VALUE '1.5'"},
      {{"record", "--endpoint", "tcp://127.0.0.1:1", "--frames", "3"}, "-o DIR is required"},
      {{"record", "--endpoint", "tcp://127.0.0.1:1", "-o", "/tmp/x"}, "--frames N is required"},
      {{"record", "--endpoint", "tcp://127.0.0.1:1", "-o", "/tmp/x", "--frames", "0"}, "--frames '0'"},
      {{"status", "--timeout", "soon", "--endpoint", "tcp://127.0.0.1:1"}, "--timeout 'soon'"},
      {{"status", "--serial", "NOPE", "--config-dir", "/nonexistent-polard-dir"}, "/nonexistent-polard-dir"},
      {{"frobnicate"}, "unknown command"},
  };
  for (const auto &c : cases) {
    auto r = polarctl(c.args);
    std::string line;
    for (const auto &a : c.args)
      line += " " + a;
    EXPECT_EQ(r.exit_code, 2) << "polarctl" << line << ":\n" << r.out;
    EXPECT_NE(r.out.find(c.expected), std::string::npos) << "polarctl" << line << ": expected '" << c.expected
                                                          << "' in:\n" << r.out;
    EXPECT_NE(r.out.find("usage"), std::string::npos) << "polarctl" << line << ": no usage hint in:\n" << r.out;
  }
  for (const char *command : {"status", "snapshot", "monitor", "get", "set", "record"}) {
    auto r = polarctl({command, "--help"});
    EXPECT_EQ(r.exit_code, 0) << command << ":\n" << r.out;
    EXPECT_NE(r.out.find(std::string("usage: polarctl ") + command), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--endpoint URL"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--serial S"), std::string::npos) << r.out;
  }
}

TEST(PolarctlArgumentsTest, ADaemonThatIsNotRunningIsNamedAsSuch) {
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(closed_port());
  for (std::vector<std::string> args : {std::vector<std::string>{"monitor", "--count", "1"},
                                        std::vector<std::string>{"get", "ExposureTime"},
                                        std::vector<std::string>{"set", "ExposureTime", "5000"},
                                        std::vector<std::string>{"record", "-o", "/tmp/polarctl-unused", "--frames", "1"},
                                        std::vector<std::string>{"status"}}) {
    args.insert(args.end(), {"--endpoint", endpoint, "--timeout", "300"});
    auto r = polarctl(args);
    EXPECT_EQ(r.exit_code, 1) << args.front() << ":\n" << r.out;
    EXPECT_NE(r.out.find("polard is not running at " + endpoint), std::string::npos) << args.front() << ":\n" << r.out;
  }
  std::error_code ec;
  fs::remove_all("/tmp/polarctl-unused", ec);

  // Something listens but never answers (a hung daemon): named differently.
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr *>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(listener, 16), 0);
  ASSERT_EQ(::getsockname(listener, reinterpret_cast<sockaddr *>(&a), &len), 0);
  const std::string silent = "tcp://127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  auto r = polarctl({"get", "ExposureTime", "--endpoint", silent, "--timeout", "300"});
  ::close(listener);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("polard at " + silent + " did not answer within 300 ms"), std::string::npos) << r.out;
}

} // namespace
} // namespace polar
