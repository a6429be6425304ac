// The camera side of the screen protocol (scene/lcd_screen_link.h): screen.txt is read when
// it changes, a bad one is reported once and the previous state kept, a new state shows from
// the frame given to poll(), and shown.txt names the first sent frame that shows it — never
// a frame rendered (ahead) with the old state.
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "lcd_test_support.h"
#include "scene/lcd_screen_link.h"
#include "scene/render.h"

namespace polar::scene {
namespace {

using test::fresh_directory;
using test::read_text;
using test::write_png;
using test::write_screen;
using test::write_text;

constexpr const char *kIdentity = "1 0 0 0 1 0 0 0 1";

std::unique_ptr<LcdScene> make_lcd() {
  auto scene = make_lcd_scene({.name = "lcd", .seed = 1, .sensor_width = 32, .sensor_height = 16}, {});
  EXPECT_TRUE(scene.ok()) << scene.message();
  return scene.ok() ? std::move(scene).value() : nullptr;
}

// S0 of sensor pixel (4, 4) in frame `index` as a fresh render shows it.
float s0_at(const Scene &scene, std::uint64_t index) {
  Truth t;
  EXPECT_TRUE(render_truth(scene, index, SensorRegion::full(32, 16), t).ok());
  return t.s0.at(4, 4);
}

class LcdScreenLinkTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fresh_directory();
    write_png(dir_ / "white.png", cv::Mat(16, 32, CV_8UC1, cv::Scalar(255)));
    write_png(dir_ / "grey.png", cv::Mat(16, 32, CV_16UC1, cv::Scalar(32768)));
    scene_ = make_lcd();
    auto link = LcdScreenLink::open(*scene_, dir_.string());
    ASSERT_TRUE(link.ok()) << link.message();
    link_.emplace(std::move(*link));
  }
  std::filesystem::path dir_;
  std::unique_ptr<LcdScene> scene_;
  std::optional<LcdScreenLink> link_;
};

TEST_F(LcdScreenLinkTest, WithoutScreenTxtTheScreenIsOffAndNothingIsAcknowledged) {
  EXPECT_TRUE(link_->poll(1).ok());
  EXPECT_EQ(scene_->state_at(1), nullptr);
  EXPECT_TRUE(link_->frame_sent(1, 65402).ok());
  EXPECT_FALSE(std::filesystem::exists(dir_ / "shown.txt"));
  EXPECT_LT(s0_at(*scene_, 1), 0.06f); // ambient only
}

TEST_F(LcdScreenLinkTest, RefusesADirectoryThatIsNotOne) {
  auto link = LcdScreenLink::open(*scene_, (dir_ / "white.png").string());
  ASSERT_FALSE(link.ok());
  EXPECT_NE(link.message().find("not a directory"), std::string::npos) << link.message();
}

TEST_F(LcdScreenLinkTest, ANewStateShowsFromTheFirstUnrenderedFrameAndIsAcknowledgedWithThatFramesId) {
  // The renderer works one frame ahead: frame 7 was rendered (prefetched) before the camera
  // took it and looked at screen.txt, so the new state applies from frame 8.
  auto prefetched = scene_->frame(7);
  write_screen(dir_, 1, "white.png", kIdentity);
  ASSERT_TRUE(link_->poll(8).ok());
  EXPECT_EQ(link_->loaded_version(), 1u);
  EXPECT_EQ(scene_->state_at(7), nullptr);
  ASSERT_NE(scene_->state_at(8), nullptr);
  EXPECT_LT(s0_at(*scene_, 7), 0.06f) << "frame 7 still shows the old state, also when rendered again";
  EXPECT_NEAR(s0_at(*scene_, 8), 0.8f + 0.05f, 1e-6f);

  EXPECT_TRUE(link_->frame_sent(7, 65408).ok());
  EXPECT_FALSE(std::filesystem::exists(dir_ / "shown.txt")) << "frame 7 does not show version 1";
  EXPECT_TRUE(link_->frame_sent(8, 65409).ok());
  EXPECT_EQ(read_text(dir_ / "shown.txt"), "polard-lcd-shown 1\nversion 1\nframe_id 65409\n");
  EXPECT_EQ(link_->acknowledged_version(), 1u);
  // Later frames of the same version leave the acknowledgement alone.
  EXPECT_TRUE(link_->frame_sent(9, 65410).ok());
  EXPECT_EQ(read_text(dir_ / "shown.txt"), "polard-lcd-shown 1\nversion 1\nframe_id 65409\n");

  // The next version, after an id wrap.
  write_screen(dir_, 2, "grey.png", "1 0 0 0 1 0 0 0 1");
  ASSERT_TRUE(link_->poll(200).ok());
  EXPECT_TRUE(link_->frame_sent(199, 65535).ok());
  EXPECT_EQ(read_text(dir_ / "shown.txt"), "polard-lcd-shown 1\nversion 1\nframe_id 65409\n");
  EXPECT_TRUE(link_->frame_sent(200, 1).ok());
  EXPECT_EQ(read_text(dir_ / "shown.txt"), "polard-lcd-shown 1\nversion 2\nframe_id 1\n");
}

TEST_F(LcdScreenLinkTest, AnUnchangedFileIsNotReadAgain) {
  write_screen(dir_, 3, "white.png", kIdentity);
  ASSERT_TRUE(link_->poll(1).ok());
  const auto state = scene_->state_at(1);
  // Same file: no new state (a re-read would be refused: version 3 is not larger than 3).
  EXPECT_TRUE(link_->poll(5).ok());
  EXPECT_EQ(scene_->state_at(5), state);
}

TEST_F(LcdScreenLinkTest, ABadFileIsReportedOnceAndThePreviousStateStays) {
  write_screen(dir_, 1, "white.png", kIdentity);
  ASSERT_TRUE(link_->poll(1).ok());
  const auto shown = scene_->state_at(1);

  struct Case {
    std::string text;
    std::string needle;
  } cases[] = {
      {"polard-lcd-screen 1\nversion 2\nimage white.png\nhomography 1 0 0 0 1 0 0 0\n",
       "line 4 (homography): has 8 numbers"},
      {"polard-lcd-screen 1\nversion x\nimage white.png\nhomography 1 0 0 0 1 0 0 0 1\n", "line 2 (version): 'x'"},
      {"polard-lcd-screen 1\nversion 1\nimage white.png\nhomography 1 0 0 0 1 0 0 0 1\n",
       "line 2 (version): 1 is not larger than the last version read, 1"},
      {"polard-lcd-screen 1\nversion 9\nimage absent.png\nhomography 1 0 0 0 1 0 0 0 1\n", "absent.png"},
      {"polard-lcd-screen 1\nversion 9\nimage ../white.png\nhomography 1 0 0 0 1 0 0 0 1\n", "line 3 (image)"},
  };
  std::uint64_t index = 2;
  for (const auto &c : cases) {
    write_text(dir_ / "screen.txt.tmp", c.text);
    std::filesystem::rename(dir_ / "screen.txt.tmp", dir_ / "screen.txt");
    Status st = link_->poll(index);
    ASSERT_FALSE(st.ok()) << c.text;
    EXPECT_NE(st.message().find(c.needle), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("screen.txt"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("keeps showing version 1"), std::string::npos) << st.message();
    EXPECT_TRUE(link_->poll(index + 1).ok()) << "reported once per file";
    EXPECT_EQ(scene_->state_at(index + 1), shown);
    index += 2;
  }
  EXPECT_EQ(link_->loaded_version(), 1u);
  // A good file after the bad ones is taken.
  write_screen(dir_, 10, "grey.png", kIdentity);
  EXPECT_TRUE(link_->poll(50).ok());
  ASSERT_NE(scene_->state_at(50), nullptr);
  EXPECT_EQ(scene_->state_at(50)->version, 10u);
}

TEST_F(LcdScreenLinkTest, AFileThatIsNotRegularIsReported) {
  std::filesystem::create_directory(dir_ / "screen.txt");
  Status st = link_->poll(1);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("screen.txt"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("stays off"), std::string::npos) << st.message();
  EXPECT_TRUE(link_->poll(2).ok()) << "reported once";
}

} // namespace
} // namespace polar::scene
