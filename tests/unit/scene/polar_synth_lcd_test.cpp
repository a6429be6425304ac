// polar-synth --scene lcd and the imperfection flags, run as a program: it renders exactly
// what the scene library renders for the screen state DIR/screen.txt describes (so a test
// can get the truth of any camera frame at or after the acknowledged id), and bad
// arguments or a bad screen file are usage errors naming the flag, line and field.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <sys/wait.h>

#include "lcd_test_support.h"
#include "scene/lcd_scene.h"
#include "scene/render.h"

namespace polar::scene {
namespace {

class PolarSynthLcd : public ::testing::Test {
protected:
  void SetUp() override {
    tool_ = std::filesystem::path(POLAR_BINARY_DIR) / "scene" / "polar-synth";
    if (!std::filesystem::exists(tool_))
      GTEST_SKIP() << tool_ << " is not built";
    dir_ = test::fresh_directory();
    screen_ = dir_ / "screen";
    std::filesystem::create_directories(screen_);
    cv::Mat image(60, 80, CV_16UC1);
    for (int y = 0; y < 60; ++y)
      for (int x = 0; x < 80; ++x)
        image.at<std::uint16_t>(y, x) = std::uint16_t((x * 811 + y * 1300) % 65536);
    test::write_png(screen_ / "pattern.png", image);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  int run(const std::string &args, std::string &err) {
    const auto err_file = (dir_ / "stderr.txt").string();
    const int status = std::system((tool_.string() + " " + args + " >/dev/null 2>" + err_file).c_str());
    err = test::read_text(err_file);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::filesystem::path tool_, dir_, screen_;
};

constexpr const char *kHomography = "1.3 0.2 30 -0.1 1.2 20 0.001 0.0005 1";

TEST_F(PolarSynthLcd, WritesTheLibrarysMosaicAndTruthOfTheScreenState) {
  test::write_screen(screen_, 4, "pattern.png", kHomography);
  std::string err;
  const std::string out = (dir_ / "out").string();
  ASSERT_EQ(run("--scene lcd --lcd-screen " + screen_.string() + " --lcd-alpha-deg -20 --lcd-gamma 1.8 --lcd-black 0.04 "
                "--lcd-gain 0.9 --lcd-ambient 0.07 --polariser-offsets-deg 1,-0.5,0.25,2 --crosstalk 0.08 --seed 2 "
                "--sensor-width 200 --sensor-height 160 --offset-x 11 --offset-y 6 --width 150 --height 120 --bits 16 "
                "--output-dir " + out,
                err),
            0)
      << err;
  auto scene = make_lcd_scene({.name = "lcd", .seed = 2, .sensor_width = 200, .sensor_height = 160},
                              {.alpha_deg = -20, .gamma = 1.8, .black = 0.04, .gain = 0.9, .ambient = 0.07});
  ASSERT_TRUE(scene.ok()) << scene.message();
  auto file = parse_screen_file(test::read_text(screen_ / "screen.txt"));
  ASSERT_TRUE(file.ok());
  auto state = load_screen_state(screen_.string(), *file);
  ASSERT_TRUE(state.ok()) << state.message();
  (*scene)->show_from(0, *state);
  const SensorRegion roi{11, 6, 150, 120};
  Exposure exposure;
  exposure.imperfections = {{1.0f, -0.5f, 0.25f, 2.0f}, 0.08f};
  ImageF mosaic;
  Truth truth;
  ASSERT_TRUE(render_frame(**scene, 0, roi, exposure, mosaic, &truth).ok());

  const cv::Mat png = cv::imread(out + "/mosaic.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.type(), CV_16UC1);
  ASSERT_EQ(png.cols, roi.width);
  ASSERT_EQ(png.rows, roi.height);
  for (int y = 0; y < roi.height; ++y)
    for (int x = 0; x < roi.width; ++x)
      ASSERT_NEAR(png.at<std::uint16_t>(y, x), std::lround(mosaic.at(x, y) * 65535.0), 1) << x << "," << y;
  int on_screen = 0;
  const std::pair<const char *, const ImageF *> planes[] = {
      {"truth_s0.tiff", &truth.s0}, {"truth_aolp.tiff", &truth.aolp}, {"truth_dolp.tiff", &truth.dolp}};
  for (const auto &[name, plane] : planes) {
    const cv::Mat t = cv::imread(out + "/" + name, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(t.type(), CV_32FC1) << name;
    for (int y = 0; y < roi.height; ++y)
      ASSERT_EQ(0, std::memcmp(t.ptr<float>(y), plane->row(y), sizeof(float) * std::size_t(roi.width)))
          << name << " row " << y;
  }
  for (std::size_t i = 0; i < truth.dolp.size(); ++i)
    on_screen += truth.dolp.data()[i] > 0.3f;
  EXPECT_GT(on_screen, 4000) << "the screen is in the region";
}

TEST_F(PolarSynthLcd, WithoutScreenTxtTheScreenIsOff) {
  std::string err;
  const std::string out = (dir_ / "off").string();
  ASSERT_EQ(run("--scene lcd --lcd-screen " + screen_.string() + " --sensor-width 64 --sensor-height 32 --output-dir " +
                    out,
                err),
            0)
      << err;
  const cv::Mat dolp = cv::imread(out + "/truth_dolp.tiff", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(dolp.empty());
  EXPECT_EQ(cv::countNonZero(dolp), 0);
}

TEST_F(PolarSynthLcd, BadArgumentsAndBadScreenFilesAreUsageErrors) {
  const std::string out = " --output-dir " + (dir_ / "bad").string();
  const std::string lcd = "--scene lcd --lcd-screen " + screen_.string() + " --sensor-width 64 --sensor-height 32";
  test::write_text(screen_ / "broken", "");
  const std::pair<std::string, std::string> cases[] = {
      {"--scene lcd" + out, "--scene lcd needs --lcd-screen DIR"},
      {"--scene ramp --lcd-screen " + screen_.string() + out, "--lcd-screen is for --scene lcd only"},
      {"--scene ramp --lcd-ambient 0.1" + out, "--lcd-ambient is for --scene lcd only"},
      {lcd + " --lcd-gamma 0" + out, "--lcd-gamma: '0' is not a number in [0.1, 10]"},
      {lcd + " --lcd-alpha-deg 200" + out, "--lcd-alpha-deg: '200' is not a number in [-180, 180]"},
      {lcd + " --lcd-gain 0" + out, "--lcd-gain: '0' is not a number in (0, 4]"},
      {lcd + " --lcd-black x" + out, "--lcd-black: 'x'"},
      {"--scene lcd --lcd-screen " + (screen_ / "broken").string() + out, "not a directory"},
      {"--scene ramp --crosstalk 0.5" + out, "--crosstalk: '0.5' is not a number in [0, 0.5)"},
      {"--scene ramp --crosstalk -0.1" + out, "--crosstalk"},
      {"--scene ramp --polariser-offsets-deg 1,2,3" + out, "--polariser-offsets-deg: '1,2,3' is not 4"},
  };
  for (const auto &[args, needle] : cases) {
    std::string err;
    EXPECT_EQ(run(args, err), 2) << args;
    EXPECT_NE(err.find(needle), std::string::npos) << args << " -> " << err;
  }
  // A bad screen.txt is an error naming the line and field (not a render of an old state).
  test::write_text(screen_ / "screen.txt", "polard-lcd-screen 1\nversion 1\nimage pattern.png\nhomography 1 2 3 2 4 6 0 0 1\n");
  std::string err;
  EXPECT_EQ(run(lcd + out, err), 2);
  EXPECT_NE(err.find("screen.txt line 4 (homography): the matrix is singular"), std::string::npos) << err;
}

} // namespace
} // namespace polar::scene
