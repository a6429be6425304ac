// polarctl record --trigger (client/synchronised_record.h) against real polard processes in
// software trigger mode, each with its own polar-fake-camera (trigger_cameras_fixture.h): N
// synchronised captures of three cameras into one recording per camera and a manifest, the
// files read back with polard's recording reader; one camera; Ctrl-C; one daemon stopped.
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "recording/recording_file.h"
#include "trigger_cameras_fixture.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace test::trigger_cameras;

constexpr int kCaptures = 5;
constexpr std::uint64_t kFirstId = 5000; // small: exact as a JSON double

class PolarctlSyncRecordTest : public TriggerCamerasTest {
protected:
  PolarctlSyncRecordTest() : TriggerCamerasTest("polarctl-sync-record-test") {}

  std::vector<std::string> record_args(const fs::path &out, std::size_t cameras, int captures = kCaptures) {
    std::vector<std::string> args = {"record", "--trigger", "--frames", std::to_string(captures), "--interval", "0.3",
                                     "--id", std::to_string(kFirstId), "-o", out.string()};
    for (std::size_t i = 0; i < cameras; ++i) {
      args.push_back("--endpoint");
      args.push_back(daemons_[i].control);
    }
    return args;
  }
};

// The frame ids in `path`, checked to be a complete recording of `serial`'s 64x48 Mono8 frames.
std::vector<std::uint64_t> recorded_frame_ids(const fs::path &path, const std::string &serial) {
  std::vector<std::uint64_t> ids;
  auto reader = recording::RecordingReader::open(path.string());
  EXPECT_TRUE(reader.ok()) << path << ": " << reader.message();
  if (!reader.ok())
    return ids;
  const auto &info = (*reader)->info();
  EXPECT_EQ(info.camera_serial, serial);
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.height, 48);
  EXPECT_EQ(info.pixel_bits, 8);
  EXPECT_TRUE((*reader)->complete()) << path;
  std::vector<std::uint16_t> codes;
  for (std::uint64_t i = 0; i < (*reader)->frames(); ++i) {
    auto record = (*reader)->record(i);
    EXPECT_TRUE(record.ok()) << record.message();
    EXPECT_TRUE((*reader)->read_codes(i, codes).ok());
    EXPECT_EQ(codes.size(), 64u * 48u);
    if (record.ok())
      ids.push_back(record->frame_id);
  }
  return ids;
}

google::protobuf::Struct parsed_manifest(const fs::path &dir) {
  const std::string text = read_text(dir / "manifest.json");
  google::protobuf::Struct parsed;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(text, &parsed).ok()) << text;
  return parsed;
}

const google::protobuf::Value &field(const google::protobuf::Value &v, const std::string &name) {
  return v.struct_value().fields().at(name);
}

TEST_F(PolarctlSyncRecordTest, ThreeCamerasFiveCapturesAndOneDaemonStopped) {
  ASSERT_NO_FATAL_FAILURE(start_three_triggered_cameras());

  const fs::path out = dir_ / "rec";
  const auto args = record_args(out, 3);
  const auto started = std::chrono::steady_clock::now();
  auto r = polarctl(args);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_EQ(r.exit_code, 0) << joined(args) << ":\n" << r.out;
  std::cout << "[ record   ] " << seconds << " s:\n" << r.out;
  EXPECT_NE(r.out.find("recorded 5 of 5 synchronised capture(s) of 3 camera(s), 0 with a miss"), std::string::npos)
      << r.out;
  // Five captures 0.3 s apart: at least 1.2 s (the interval holds) and no stall.
  EXPECT_GE(seconds, 1.2) << r.out;
  EXPECT_LT(seconds, 20.0) << r.out;

  const auto manifest = parsed_manifest(out);
  const auto &captures = manifest.fields().at("captures").list_value().values();
  ASSERT_EQ(captures.size(), kCaptures) << read_text(out / "manifest.json");
  EXPECT_EQ(manifest.fields().at("missed_captures").number_value(), 0);
  // Per camera, in capture order: the frame id the manifest names.
  std::map<std::string, std::vector<std::uint64_t>> manifest_ids;
  for (int k = 0; k < kCaptures; ++k) {
    const auto &capture = captures[k];
    const double id = field(capture, "trigger_id").number_value();
    EXPECT_EQ(id, double(kFirstId + std::uint64_t(k)));
    EXPECT_EQ(field(capture, "missed").list_value().values_size(), 0);
    const auto &cameras = field(capture, "cameras").list_value().values();
    ASSERT_EQ(cameras.size(), 3) << "capture " << k + 1;
    for (const auto &c : cameras) {
      EXPECT_EQ(field(field(c, "trigger"), "trigger_id").number_value(), id) << "capture " << k + 1;
      EXPECT_EQ(field(c, "file").string_value(), field(c, "serial").string_value() + ".h5");
      EXPECT_GT(field(field(c, "trigger"), "issued_ns").number_value(), 0);
      manifest_ids[field(c, "serial").string_value()].push_back(std::uint64_t(field(c, "frame_id").number_value()));
    }
    EXPECT_TRUE(field(capture, "issued_spread_ns").has_number_value());
    EXPECT_TRUE(field(capture, "arrival_spread_ns").has_number_value());
  }
  for (const auto &d : daemons_) {
    const auto ids = recorded_frame_ids(out / (d.serial + ".h5"), d.serial);
    ASSERT_EQ(ids.size(), std::size_t(kCaptures)) << d.serial;
    for (std::size_t i = 1; i < ids.size(); ++i)
      EXPECT_GT(ids[i], ids[i - 1]) << d.serial << ": frame ids of successive captures";
    EXPECT_EQ(ids, manifest_ids[d.serial]) << d.serial << ": the file holds the frames the manifest names";
  }

  // One daemon: the same, one file.
  const fs::path single = dir_ / "single";
  auto one = polarctl(record_args(single, 1, 2));
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_EQ(recorded_frame_ids(single / (daemons_[0].serial + ".h5"), daemons_[0].serial).size(), 2u);
  EXPECT_EQ(parsed_manifest(single).fields().at("captures").list_value().values_size(), 2);

  // Ctrl-C: the run stops after the current capture, every file closed with its frames, exit 1.
  const fs::path stopped = dir_ / "stopped";
  auto stopped_args = record_args(stopped, 3, 1000);
  stopped_args.insert(stopped_args.begin(), test::binary("client/polarctl"));
  test::ChildProcess running(stopped_args);
  std::this_thread::sleep_for(1200ms);
  EXPECT_EQ(running.stop(SIGINT, 15s), std::optional<int>(1)) << running.output();
  EXPECT_NE(running.output().find("stopped by a signal after "), std::string::npos) << running.output();
  const auto stopped_manifest = parsed_manifest(stopped);
  EXPECT_TRUE(stopped_manifest.fields().at("interrupted").bool_value());
  const auto made = std::size_t(stopped_manifest.fields().at("captures_made").number_value());
  EXPECT_GE(made, 1u);
  EXPECT_LT(made, 1000u);
  EXPECT_EQ(stopped_manifest.fields().at("missed_captures").number_value(), 0) << read_text(stopped / "manifest.json");
  for (const auto &d : daemons_)
    EXPECT_EQ(recorded_frame_ids(stopped / (d.serial + ".h5"), d.serial).size(), made) << d.serial;

  // One daemon stopped before the start: every capture misses it, the others' files are whole, exit 1.
  Daemon &gone = daemons_[2];
  ASSERT_EQ(gone.polard->stop(SIGTERM, 10s), std::optional<int>(0)) << gone.polard->output();
  const fs::path partial = dir_ / "partial";
  const auto partial_args = record_args(partial, 3);
  auto p = polarctl(partial_args);
  EXPECT_EQ(p.exit_code, 1) << joined(partial_args) << ":\n" << p.out;
  std::cout << "[ partial  ]\n" << p.out;
  EXPECT_NE(p.out.find("camera at " + gone.control + " missed trigger " + std::to_string(kFirstId)), std::string::npos)
      << p.out;
  const auto partial_manifest = parsed_manifest(partial);
  const auto &partial_captures = partial_manifest.fields().at("captures").list_value().values();
  ASSERT_EQ(partial_captures.size(), kCaptures) << read_text(partial / "manifest.json");
  EXPECT_EQ(partial_manifest.fields().at("missed_captures").number_value(), kCaptures);
  for (const auto &capture : partial_captures) {
    const auto &missed = field(capture, "missed").list_value().values();
    ASSERT_EQ(missed.size(), 1);
    EXPECT_EQ(field(missed[0], "endpoint").string_value(), gone.control);
    EXPECT_NE(field(missed[0], "error").string_value().find("nothing listens"), std::string::npos);
    EXPECT_EQ(field(capture, "cameras").list_value().values_size(), 2);
  }
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_EQ(recorded_frame_ids(partial / (daemons_[i].serial + ".h5"), daemons_[i].serial).size(),
              std::size_t(kCaptures))
        << daemons_[i].serial;
  EXPECT_FALSE(fs::exists(partial / (gone.serial + ".h5")));
}

TEST_F(PolarctlSyncRecordTest, UsageErrorsNameTheFlag) {
  // No daemon needed: the usage error comes first, nothing is created.
  const std::string out = (dir_ / "x").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--trigger", "-o", out}, "--frames"},
      {{"--trigger", "--frames", "3", "--interval", "0", "-o", out}, "--interval"},
      {{"--trigger", "--frames", "3", "--interval", "-1", "-o", out}, "--interval"},
      {{"--interval", "1", "-o", out}, "--interval needs --trigger"},
      {{"--trigger", "--frames", "3", "-o", out + ".h5"}, "-o DIR"},
      {{"--trigger", "--frames", "3", "--seconds", "2", "-o", out}, "--seconds"},
  };
  for (const auto &[extra, message] : cases) {
    std::vector<std::string> args = {"record", "--endpoint", "tcp://127.0.0.1:1", "--endpoint", "tcp://127.0.0.1:2"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto r = polarctl(args);
    EXPECT_EQ(r.exit_code, 2) << joined(args) << ":\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << joined(args) << ":\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

} // namespace
} // namespace polar
