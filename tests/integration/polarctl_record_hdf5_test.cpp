// polarctl record -o REC.h5 and polarctl info against a real polard serving polar-fake-camera:
// every recorded frame is the camera's frame bit for bit (recomputed from its frame id), and a
// recorder killed with SIGKILL leaves a file that RecordingReader and h5py (/usr/bin/python3)
// open with every complete frame.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <gtest/gtest.h>
#include <iterator>
#include <optional>
#include <string>
#include <sys/mount.h>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "../fake-camera/capture_settings.h"
#include "../fake-camera/frame_index.h"
#include "child_process.h"
#include "core/pixel_format.h"
#include "core/sensor_codes.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/frame.pb.h"
#include "recording/recording_file.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;
using test::ChildProcess;
using test::CommandResult;

CommandResult polarctl(std::vector<std::string> args) {
  args.insert(args.begin(), binary("client/polarctl"));
  return test::run_command(args, 60s);
}

// The fake camera's codes for the frame with this id and record (320x256 Mono12p at the
// recorded exposure), recomputed from the scene the way the camera renders it.
std::vector<std::uint16_t> camera_codes(const recording::FrameRecord &r, int width, int height) {
  auto scene = scene::make_scene({.name = "spheres", .seed = 0});
  EXPECT_TRUE(scene.ok()) << scene.message();
  const auto index = fake_camera::first_index_for_frame_id(r.frame_id);
  EXPECT_TRUE(index.has_value()) << r.frame_id;
  fake_camera::CaptureSettings settings;
  settings.region = scene::SensorRegion{0, 0, width, height};
  settings.pixel_format = *fake_camera::pixel_format_code("Mono12p");
  settings.exposure_us = std::uint32_t(std::lround(r.exposure_us));
  ImageF rendered;
  EXPECT_TRUE(scene::render_frame(**scene, index.value_or(0), settings.region, settings.exposure(), rendered).ok());
  const PixelFormatInfo &format = **find_pixel_format("Mono12p");
  std::vector<std::uint8_t> bytes;
  encode_mosaic(format, rendered, bytes);
  std::vector<std::uint16_t> codes;
  EXPECT_TRUE(decode_codes(format, bytes, width, height, codes).ok());
  return codes;
}

void expect_camera_frames(const recording::RecordingReader &r) {
  std::vector<std::uint16_t> codes;
  std::uint64_t last_sequence = 0;
  for (std::uint64_t i = 0; i < r.frames(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    auto rec = r.record(i);
    ASSERT_TRUE(rec.ok()) << rec.message();
    EXPECT_GT(rec->sequence, last_sequence);
    EXPECT_EQ(rec->lost_before, last_sequence == 0 ? rec->lost_before : rec->sequence - last_sequence - 1);
    last_sequence = rec->sequence;
    EXPECT_GT(rec->host_timestamp_ns, 0u);
    ASSERT_TRUE(r.read_codes(i, codes).ok());
    const auto want = camera_codes(*rec, r.info().width, r.info().height);
    std::size_t mismatches = 0, first = 0;
    for (std::size_t k = 0; k < want.size(); ++k)
      if (codes[k] != want[k] && mismatches++ == 0)
        first = k;
    EXPECT_EQ(mismatches, 0u) << "first at pixel " << first << ": recorded " << codes[first] << ", the camera sent "
                              << want[first] << " (frame id " << rec->frame_id << ")";
  }
}

// h5py on the file as any user would: min of the extents, every frame read, the attribute types.
CommandResult h5py_check(const fs::path &file) {
  const std::string script = R"(
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], 'r')
a = f.attrs
assert a['polard_format'] == 'polard-recording' and isinstance(a['pixel_format'], str), dict(a)
assert int(a['polard_format_version']) == 1 and int(a['pixel_bits']) == 12
h, w = int(a['height']), int(a['width'])
m, fr = f['mosaic'], f['frames']
assert m.dtype == np.uint16 and m.shape[1:] == (h, w) and m.chunks == (1, h, w), (m.dtype, m.shape, m.chunks)
names = ('frame_id', 'sequence', 'session', 'timestamp_ns', 'host_timestamp_ns', 'exposure_us', 'gain_db',
         'phase_dx', 'phase_dy', 'lost_before')
assert fr.dtype.names == names, fr.dtype.names
assert set(f['losses'].dtype.names) == {'after_sequence', 'count', 'cause'}
n = min(m.shape[0], fr.shape[0])
seq = [int(fr[i]['sequence']) for i in range(n)]
assert seq == sorted(seq) and len(set(seq)) == n, seq
for i in range(n):
    assert int(m[i].max()) <= 4095
print('h5py frames', n, 'complete', int(a['complete']), 'first_sequence', seq[0] if seq else 0)
)";
  return test::run_command({"/usr/bin/python3", "-c", script, file.string()}, 120s);
}

class PolarctlRecordHdf5Test : public test::LiveDaemonTest {
protected:
  PolarctlRecordHdf5Test() : LiveDaemonTest("polarctl-record-h5") {}

  std::string start_daemon(const std::string &serial, const std::string &planes = "intensity,raw") {
    const std::string config = write_config(serial, "", planes);
    test::DaemonEndpoints &endpoints = endpoints_;
    std::string error;
    daemon_ = test::start_polard(config, endpoints, error);
    if (!daemon_) {
      ADD_FAILURE() << error;
      return {};
    }
    EXPECT_TRUE(daemon_->wait_for_output("streaming", 30s)) << daemon_->output();
    return endpoints.control;
  }
  test::DaemonEndpoints endpoints_;
};

TEST_F(PolarctlRecordHdf5Test, RecordsTheCamerasFramesBitForBitAndInfoSummarisesThem) {
  const std::string serial = test::unique_serial("RH", "B");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial));
  const std::string control = start_daemon(serial);
  ASSERT_FALSE(control.empty());

  const fs::path file = dir_ / "rec.h5";
  auto record = polarctl({"record", "--endpoint", control, "-o", file.string(), "--frames", "5", "--compression",
                          "shuffle-deflate:1", "--queue", "4"});
  ASSERT_EQ(record.exit_code, 0) << record.out << "\npolard:\n" << daemon_->output();
  EXPECT_NE(record.out.find("recorded 5 frame(s) of " + serial + "/polar to " + file.string()), std::string::npos)
      << record.out;

  auto reader = recording::RecordingReader::open(file.string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  const recording::RecordingReader &r = **reader;
  EXPECT_TRUE(r.complete());
  ASSERT_EQ(r.frames(), 5u);
  EXPECT_EQ(r.info().source, "polarctl record");
  EXPECT_EQ(r.info().camera_serial, serial);
  EXPECT_EQ(r.info().pixel_format, "Mono12p");
  EXPECT_EQ(r.info().pixel_bits, 12);
  EXPECT_EQ(r.info().width, 320);
  EXPECT_EQ(r.info().height, 256);
  EXPECT_EQ(r.info().compression.name(), "shuffle-deflate:1");
  EXPECT_NE(r.info().config.find("[camera]\n"), std::string::npos) << r.info().config;
  EXPECT_NE(r.info().config.find("serial = " + serial), std::string::npos) << r.info().config;
  std::uint64_t lost_in_rows = 0;
  for (std::uint64_t i = 0; i < r.frames(); ++i)
    lost_in_rows += r.record(i)->lost_before;
  EXPECT_EQ(r.frames_lost(), lost_in_rows);
  expect_camera_frames(r);

  auto h5py = h5py_check(file);
  EXPECT_EQ(h5py.exit_code, 0) << h5py.out;
  EXPECT_NE(h5py.out.find("h5py frames 5 complete 1"), std::string::npos) << h5py.out;

  auto info = polarctl({"info", file.string()});
  EXPECT_EQ(info.exit_code, 0) << info.out;
  const std::vector<std::string> lines = {"(serial " + serial + ")", "format       Mono12p, 12 bits, 320x256",
                                         "frames       5 (", "compression  shuffle-deflate:1, ratio ",
                                         "planes       none"};
  for (const std::string &text : lines)
    EXPECT_NE(info.out.find(text), std::string::npos) << "no '" << text << "' in:\n" << info.out;
  auto json = polarctl({"info", "--json", file.string()});
  EXPECT_EQ(json.exit_code, 0) << json.out;
  for (const char *text : {"\"frames\": 5,", "\"complete\": true", "\"pixel_format\": \"Mono12p\"",
                           "\"lost_by_cause\": {\"writer_queue_full\": 0"})
    EXPECT_NE(json.out.find(text), std::string::npos) << "no '" << text << "' in:\n" << json.out;

  // A recording is never overwritten; a bad --compression is a usage error naming the forms.
  auto again = polarctl({"record", "--endpoint", control, "-o", file.string(), "--frames", "1"});
  EXPECT_EQ(again.exit_code, 1) << again.out;
  EXPECT_NE(again.out.find("exists; a recording is never overwritten"), std::string::npos) << again.out;
  auto bad = polarctl({"record", "--endpoint", control, "-o", (dir_ / "x.h5").string(), "--compression", "lz4"});
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("compression 'lz4' is not known; accepted: none, deflate"), std::string::npos) << bad.out;
  auto dir_only = polarctl({"record", "--endpoint", control, "-o", (dir_ / "d").string(), "--seconds", "1"});
  EXPECT_EQ(dir_only.exit_code, 2) << dir_only.out;
  EXPECT_NE(dir_only.out.find("--seconds is for an HDF5 recording"), std::string::npos) << dir_only.out;
  auto not_rec = polarctl({"info", (dir_ / "missing.h5").string()});
  EXPECT_EQ(not_rec.exit_code, 1) << not_rec.out;
  EXPECT_NE(not_rec.out.find("does not exist"), std::string::npos) << not_rec.out;
}

// One published message as this test's own subscriber received it.
struct Published {
  v1::FrameHeader header;
  std::vector<zmq::message_t> parts;
};

std::optional<Published> receive(zmq::socket_t &sub) {
  std::vector<zmq::message_t> parts;
  if (!zmq::recv_multipart(sub, std::back_inserter(parts)) || parts.size() < 2)
    return std::nullopt;
  Published p;
  if (!p.header.ParseFromArray(parts[1].data(), int(parts[1].size())) ||
      std::size_t(p.header.planes_size()) + 2 != parts.size())
    return std::nullopt;
  for (std::size_t i = 2; i < parts.size(); ++i)
    p.parts.push_back(std::move(parts[i]));
  return p;
}

// --planes intensity,aolp,dolp: /planes/<name> of every recorded frame is the plane polard
// published in that message (F32: the very floats), read back with RecordingReader::read_plane.
TEST_F(PolarctlRecordHdf5Test, PlanesAreStoredAsPublished) {
  const std::string serial = test::unique_serial("RH", "P");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial));
  const std::string control = start_daemon(serial, "intensity,aolp,dolp,raw");
  ASSERT_FALSE(control.empty());

  // Our own subscriber, joined (one message received) before polarctl subscribes.
  zmq::context_t context(1);
  zmq::socket_t sub(context, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 15000);
  sub.set(zmq::sockopt::rcvhwm, 0);
  sub.set(zmq::sockopt::subscribe, serial + "/polar");
  sub.connect(endpoints_.publish);
  ASSERT_TRUE(receive(sub).has_value()) << daemon_->output();

  const fs::path file = dir_ / "planes.h5";
  auto record = polarctl({"record", "--endpoint", control, "-o", file.string(), "--frames", "3", "--planes",
                          "intensity,aolp,dolp"});
  ASSERT_EQ(record.exit_code, 0) << record.out << "\npolard:\n" << daemon_->output();
  auto reader = recording::RecordingReader::open(file.string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  const recording::RecordingReader &r = **reader;
  ASSERT_EQ(r.frames(), 3u);
  EXPECT_EQ(r.info().planes, (std::vector<std::string>{"intensity", "aolp", "dolp"}));
  expect_camera_frames(r);

  const std::vector<std::pair<std::string, v1::PlaneKind>> kinds = {
      {"intensity", v1::PLANE_KIND_INTENSITY}, {"aolp", v1::PLANE_KIND_AOLP}, {"dolp", v1::PLANE_KIND_DOLP}};
  std::vector<float> plane;
  for (std::uint64_t i = 0; i < r.frames(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    auto rec = r.record(i);
    ASSERT_TRUE(rec.ok()) << rec.message();
    std::optional<Published> message;
    while (!message || message->header.sequence() < rec->sequence) {
      message = receive(sub);
      ASSERT_TRUE(message.has_value()) << "no published message with sequence " << rec->sequence;
    }
    ASSERT_EQ(message->header.sequence(), rec->sequence) << "our subscriber lost it";
    for (const auto &[name, kind] : kinds) {
      SCOPED_TRACE(name);
      int at = -1;
      for (int k = 0; k < message->header.planes_size(); ++k)
        if (message->header.planes(k).kind() == kind)
          at = k;
      ASSERT_GE(at, 0);
      const auto &d = message->header.planes(at);
      ASSERT_EQ(d.dtype(), v1::PLANE_DTYPE_F32);
      ASSERT_EQ(d.width(), std::uint32_t(r.info().width));
      ASSERT_EQ(d.height(), std::uint32_t(r.info().height));
      ASSERT_TRUE(r.read_plane(i, name, plane).ok());
      const zmq::message_t &part = message->parts[std::size_t(at)];
      ASSERT_EQ(part.size(), plane.size() * sizeof(float));
      // Bit for bit (NaN included): F32 planes are sent with scale 1, offset 0.
      EXPECT_EQ(std::memcmp(part.data(), plane.data(), part.size()), 0);
    }
  }

  // A name polard's config does not know is a usage error naming it; a known one it does not
  // publish is refused before subscribing, naming what it publishes.
  auto bad = polarctl({"record", "--endpoint", control, "-o", (dir_ / "bad.h5").string(), "--frames", "1",
                       "--planes", "intensity,phase"});
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--planes: 'phase' is not a plane; accepted: intensity, aolp, dolp, s1, s2"),
            std::string::npos)
      << bad.out;
  auto unpublished = polarctl({"record", "--endpoint", control, "-o", (dir_ / "s1.h5").string(), "--frames", "1",
                               "--planes", "dolp,s1"});
  EXPECT_EQ(unpublished.exit_code, 1) << unpublished.out;
  EXPECT_NE(unpublished.out.find("--planes s1: polard's stream " + serial +
                                 "/polar has no s1 plane (it publishes intensity, aolp, dolp, raw)"),
            std::string::npos)
      << unpublished.out;
  EXPECT_FALSE(fs::exists(dir_ / "s1.h5"));
  auto on_dir = polarctl({"record", "--endpoint", control, "-o", (dir_ / "d").string(), "--frames", "1",
                          "--planes", "dolp"});
  EXPECT_EQ(on_dir.exit_code, 2) << on_dir.out;
  EXPECT_NE(on_dir.out.find("--planes is for an HDF5 recording"), std::string::npos) << on_dir.out;
}

// Waits until the file being written holds at least `frames` complete frames (read without
// locking, while the writer runs).
std::uint64_t wait_for_frames(const fs::path &file, std::uint64_t frames, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::uint64_t seen = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto r = recording::RecordingReader::open(file.string()); r.ok())
      seen = (*r)->frames();
    if (seen >= frames)
      break;
    std::this_thread::sleep_for(50ms);
  }
  return seen;
}

TEST_F(PolarctlRecordHdf5Test, AKilledRecorderLeavesEveryCompleteFrameReadable) {
  const std::string serial = test::unique_serial("RH", "K");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial, {"--fps", "30"}));
  const std::string control = start_daemon(serial);
  ASSERT_FALSE(control.empty());

  // SIGKILL mid-run: no chance to close; every frame before the kill must be there.
  const fs::path killed = dir_ / "killed.h5";
  std::uint64_t before_kill = 0;
  {
    ChildProcess running({binary("client/polarctl"), "record", "--endpoint", control, "-o", killed.string()});
    before_kill = wait_for_frames(killed, 8, 30s);
    ASSERT_GE(before_kill, 8u) << running.output();
    ::kill(running.pid(), SIGKILL);
    running.stop(SIGKILL, 10s);
  }
  auto reader = recording::RecordingReader::open(killed.string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  EXPECT_FALSE((*reader)->complete());
  EXPECT_GE((*reader)->frames(), before_kill);
  expect_camera_frames(**reader);
  auto h5py = h5py_check(killed);
  EXPECT_EQ(h5py.exit_code, 0) << h5py.out;
  EXPECT_NE(h5py.out.find("h5py frames " + std::to_string((*reader)->frames()) + " complete 0"), std::string::npos)
      << h5py.out;

  // SIGINT: finish(false), a clean exit, a readable file marked incomplete.
  const fs::path stopped = dir_ / "stopped.h5";
  {
    ChildProcess running({binary("client/polarctl"), "record", "--endpoint", control, "-o", stopped.string()});
    ASSERT_GE(wait_for_frames(stopped, 3, 30s), 3u) << running.output();
    EXPECT_EQ(running.stop(SIGINT, 20s), std::optional<int>(0)) << running.output();
    EXPECT_NE(running.output().find("marked incomplete"), std::string::npos) << running.output();
  }
  auto interrupted = recording::RecordingReader::open(stopped.string());
  ASSERT_TRUE(interrupted.ok()) << interrupted.message();
  EXPECT_FALSE((*interrupted)->complete());
  EXPECT_GE((*interrupted)->frames(), 3u);
  expect_camera_frames(**interrupted);
}

// A full disk stops the recording with the error named, never silently; the frames before it stay.
TEST_F(PolarctlRecordHdf5Test, AFullDiskStopsTheRecordingAndSaysSo) {
  const fs::path mnt = dir_ / "tmpfs";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=2m") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno) << ")";
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string serial = test::unique_serial("RH", "D");
  ASSERT_NO_FATAL_FAILURE(start_camera(serial, {"--fps", "30"}));
  const std::string control = start_daemon(serial);
  ASSERT_FALSE(control.empty());

  // 320x256 codes are 160 KB a frame: about 12 fit in 2 MB.
  const fs::path file = mnt / "full.h5";
  auto record = polarctl({"record", "--endpoint", control, "-o", file.string(), "--frames", "100"});
  EXPECT_EQ(record.exit_code, 1) << record.out;
  EXPECT_NE(record.out.find("polarctl record: writing stopped: recording " + file.string() + ": cannot"),
            std::string::npos)
      << record.out;
  EXPECT_NE(record.out.find("(disk full?)"), std::string::npos) << record.out;
  EXPECT_NE(record.out.find("marked incomplete"), std::string::npos) << record.out;
  auto reader = recording::RecordingReader::open(file.string());
  ASSERT_TRUE(reader.ok()) << reader.message();
  EXPECT_FALSE((*reader)->complete());
  EXPECT_GE((*reader)->frames(), 5u);
  EXPECT_LT((*reader)->frames(), 100u);
  expect_camera_frames(**reader);
}

} // namespace
} // namespace polar
