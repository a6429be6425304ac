// polar-fake-camera --scene lcd with real processes: the test plays the acquisition tool's
// simulated display (writes an image and DIR/screen.txt), waits for the camera's DIR/shown.txt
// and checks, through polard's published raw frames, that every frame whose id is at or
// after the acknowledged one shows the new screen (code for code what the scene library
// renders for that state) and every frame before it the old one: the frame rendered ahead
// with the old state is never the acknowledged one. Run it in a private network namespace
// (unshare -n) when other fake cameras may be serving loopback.
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "child_process.h"
#include "core/pixel_format.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/frame.pb.h"
#include "received_frame.h"
#include "scene/lcd_scene.h"
#include "scene/render.h"
#include "../fake-camera/frame_index.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Codes = std::vector<std::uint16_t>;

constexpr int kWidth = 320, kHeight = 256, kOffsetX = 1000, kOffsetY = 800, kBits = 12;
// The screen: 200x150 pixels, a little rotated and tilted, inside the window.
constexpr const char *kHomography = "1.2 0.1 1040 -0.05 1.1 840 1e-05 0 1";

// The codes the camera sends for a screen state (nullopt: off): the scene library's render
// of the window at the nominal exposure, through the camera's Mono12p encoder.
Codes expected_codes(const fs::path &dir, const std::optional<std::string> &screen_txt) {
  auto scene = scene::make_lcd_scene({.name = "lcd", .seed = 0}, {});
  EXPECT_TRUE(scene.ok()) << scene.message();
  if (screen_txt) {
    auto file = scene::parse_screen_file(*screen_txt);
    EXPECT_TRUE(file.ok()) << file.message();
    auto state = scene::load_screen_state(dir.string(), *file);
    EXPECT_TRUE(state.ok()) << state.message();
    (*scene)->show_from(0, *state);
  }
  ImageF mosaic;
  EXPECT_TRUE(scene::render_frame(**scene, 0, {kOffsetX, kOffsetY, kWidth, kHeight}, {}, mosaic).ok());
  const auto format = find_pixel_format("Mono12p");
  std::vector<std::uint8_t> bytes;
  encode_mosaic(**format, mosaic, bytes);
  ImageF decoded;
  EXPECT_TRUE(decode_mosaic(**format, bytes, kWidth, kHeight, decoded).ok());
  Codes codes(decoded.size());
  for (std::size_t k = 0; k < codes.size(); ++k)
    codes[k] = std::uint16_t(std::lround(double(decoded.data()[k]) * ((1 << kBits) - 1)));
  return codes;
}

std::string screen_text(std::uint64_t version, const std::string &image) {
  return "polard-lcd-screen 1\nversion " + std::to_string(version) + "\nimage " + image + "\nhomography " +
         kHomography + "\n";
}

void write_file(const fs::path &path, const std::string &text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

struct Shown {
  std::uint64_t version = 0, frame_id = 0;
};

std::optional<Shown> read_shown(const fs::path &dir) {
  std::ifstream in(dir / "shown.txt");
  std::string magic, one, version_word, id_word;
  Shown s;
  if (!(in >> magic >> one >> version_word >> s.version >> id_word >> s.frame_id) || magic != "polard-lcd-shown" ||
      one != "1" || version_word != "version" || id_word != "frame_id")
    return std::nullopt;
  return s;
}

// The documented comparison of 16-bit frame ids (tests/fake-camera/README.md): a difference in [0, 32768) is at or after.
bool at_or_after(std::uint64_t id, std::uint64_t reference) { return ((id - reference) & 0xffff) < 32768; }

class FakeCameraLcdTest : public test::LiveDaemonTest {
protected:
  FakeCameraLcdTest() : LiveDaemonTest("polar-lcd-test") {}
  std::string outputs() {
    camera_->wait_for_output("\x01", 200ms);
    if (daemon_)
      daemon_->wait_for_output("\x01", 200ms);
    return "\ncamera:\n" + camera_->output() + "\npolard:\n" + (daemon_ ? daemon_->output() : "");
  }
  test::DaemonEndpoints endpoints_;
  zmq::context_t context_{1};
};

TEST_F(FakeCameraLcdTest, FramesFromTheAcknowledgedIdOnShowTheNewScreenAndEarlierOnesTheOld) {
  const fs::path screen = dir_ / "screen";
  fs::create_directories(screen);
  // Three images that differ everywhere on the screen: black, white, a gradient.
  cv::Mat black(150, 200, CV_8UC1, cv::Scalar(0)), white(150, 200, CV_8UC1, cv::Scalar(255));
  cv::Mat gradient(150, 200, CV_16UC1);
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x)
      gradient.at<std::uint16_t>(y, x) = std::uint16_t(300 * x + 20 * y);
  ASSERT_TRUE(cv::imwrite((screen / "black.png").string(), black));
  ASSERT_TRUE(cv::imwrite((screen / "white.png").string(), white));
  ASSERT_TRUE(cv::imwrite((screen / "gradient.png").string(), gradient));

  const std::string serial = test::unique_serial("LC", "D");
  start_camera(serial, {"--scene", "lcd", "--lcd-screen", screen.string(), "--offset-x", std::to_string(kOffsetX),
                        "--offset-y", std::to_string(kOffsetY), "--fps", "20"});
  ASSERT_FALSE(HasFatalFailure());
  std::string error;
  daemon_ = test::start_polard(write_config(serial, "", "raw"), endpoints_, error);
  ASSERT_TRUE(daemon_) << error;
  zmq::socket_t sub(context_, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 15000);
  sub.set(zmq::sockopt::subscribe, serial + "/polar");
  sub.connect(endpoints_.publish);

  // Before any screen.txt: the screen is off, and nothing is acknowledged.
  Codes previous = expected_codes(screen, std::nullopt);
  {
    auto r = test::receive_frame(sub);
    ASSERT_TRUE(r) << "no frame within 15 s" << outputs();
    ASSERT_EQ(r->header.roi().offset_x(), std::uint32_t(kOffsetX));
    ASSERT_EQ(r->header.roi().offset_y(), std::uint32_t(kOffsetY));
    EXPECT_EQ(test::raw_plane_codes(*r), previous) << "screen off" << outputs();
    EXPECT_FALSE(fs::exists(screen / "shown.txt"));
  }

  const char *images[] = {"white.png", "gradient.png", "black.png", "white.png"};
  int old_frames_seen = 0;
  for (std::uint64_t version = 1; version <= 4; ++version) {
    const std::string text = screen_text(version * 10, images[version - 1]);
    const Codes next = expected_codes(screen, text);
    ASSERT_NE(next, previous);
    write_file(screen / "screen.txt.tmp", text);
    fs::rename(screen / "screen.txt.tmp", screen / "screen.txt");
    // Until the acknowledgement, and after it, every frame is the old or the new screen;
    // which one is decided by its id against the acknowledged id.
    std::optional<Shown> shown;
    std::vector<std::pair<std::uint64_t, bool>> frames; // id, shows the new screen
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    bool seen_new_after_ack = false;
    while (!seen_new_after_ack && std::chrono::steady_clock::now() < deadline) {
      auto r = test::receive_frame(sub);
      ASSERT_TRUE(r) << "no frame within 15 s" << outputs();
      const auto codes = test::raw_plane_codes(*r);
      ASSERT_TRUE(codes) << "no raw plane";
      const bool is_new = *codes == next;
      ASSERT_TRUE(is_new || *codes == previous)
          << "frame id " << r->header.frame_id() << " shows neither version " << (version - 1) * 10 << " nor "
          << version * 10 << outputs();
      frames.emplace_back(r->header.frame_id(), is_new);
      if (!shown) {
        shown = read_shown(screen);
        if (shown && shown->version != version * 10)
          shown.reset(); // still the previous acknowledgement
      }
      if (shown && is_new && at_or_after(r->header.frame_id(), shown->frame_id))
        seen_new_after_ack = true;
    }
    ASSERT_TRUE(shown) << "no shown.txt for version " << version * 10 << outputs();
    ASSERT_TRUE(seen_new_after_ack) << outputs();
    for (const auto &[id, is_new] : frames) {
      EXPECT_EQ(is_new, at_or_after(id, shown->frame_id))
          << "version " << version * 10 << " acknowledged at frame id " << shown->frame_id << ", frame id " << id
          << (is_new ? " shows it" : " does not show it");
      old_frames_seen += !is_new;
    }
    previous = next;
  }
  // The polling loop sees old frames after most writes (the camera renders one ahead).
  EXPECT_GT(old_frames_seen, 0);

  // A bad screen.txt: one log line naming the line and field, and the screen stays.
  write_file(screen / "screen.txt.tmp", "polard-lcd-screen 1\nversion 99\nimage white.png\nhomography 1 0 0\n");
  fs::rename(screen / "screen.txt.tmp", screen / "screen.txt");
  std::this_thread::sleep_for(500ms);
  for (int n = 0; n < 3; ++n) {
    auto r = test::receive_frame(sub);
    ASSERT_TRUE(r);
    EXPECT_EQ(test::raw_plane_codes(*r), previous) << "the last good screen stays";
  }
  const std::string out = outputs();
  const std::string line = "screen.txt line 4 (homography): has 3 numbers";
  const auto first = out.find(line);
  EXPECT_NE(first, std::string::npos) << out;
  EXPECT_EQ(out.find(line, first + 1), std::string::npos) << "reported once" << out;
  EXPECT_NE(out.find("keeps showing version 40"), std::string::npos) << out;
  EXPECT_EQ(read_shown(screen)->version, 40u);
}

TEST_F(FakeCameraLcdTest, LcdOptionsAreCheckedBeforeServing) {
  struct Case {
    std::vector<std::string> args;
    std::string needle;
  } cases[] = {
      {{"--scene", "lcd"}, "--scene lcd needs --lcd-screen DIR"},
      {{"--lcd-screen", dir_.string()}, "--lcd-screen is for --scene lcd only"},
      {{"--scene", "lcd", "--lcd-screen", (dir_ / "absent").string()}, "is not a directory"},
      {{"--scene", "lcd", "--lcd-screen", dir_.string(), "--prerender", "4"}, "--prerender cannot be used"},
      {{"--scene", "lcd", "--lcd-screen", dir_.string(), "--lcd-gamma", "20"}, "--lcd-gamma: '20' is invalid; accepted: a number in [0.1, 10]"},
      {{"--crosstalk", "0.7"}, "--crosstalk: '0.7' is invalid; accepted: a number in [0, 0.5)"},
      {{"--polariser-offsets-deg", "1,2"}, "4 comma-separated numbers"},
  };
  for (const auto &c : cases) {
    std::vector<std::string> argv = {test::binary("tests/polar-fake-camera"), "--serial", "LCDX"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const auto result = test::run_command(argv, 20s);
    EXPECT_EQ(result.exit_code, 2) << result.out;
    EXPECT_NE(result.out.find(c.needle), std::string::npos) << result.out;
  }
}

} // namespace
} // namespace polar
