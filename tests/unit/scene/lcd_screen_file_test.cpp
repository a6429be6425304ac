// The simulated screen's files (scene/lcd_screen_file.h): screen.txt's parser with every
// refusal naming the line, field and value; the image's checks; shown.txt.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "lcd_test_support.h"
#include "scene/lcd_screen_file.h"

namespace polar::scene {
namespace {

using test::fresh_directory;
using test::write_png;
using test::write_text;

const std::string kGood = "polard-lcd-screen 1\nversion 7\nimage board-0.png\nhomography 1.5 0.1 100 -0.2 1.4 50 "
                          "1e-05 -2e-05 1\n";

std::string with_line(int line, const std::string &replacement) {
  std::string lines[4] = {"polard-lcd-screen 1", "version 7", "image board-0.png",
                          "homography 1.5 0.1 100 -0.2 1.4 50 1e-05 -2e-05 1"};
  lines[line - 1] = replacement;
  return lines[0] + "\n" + lines[1] + "\n" + lines[2] + "\n" + lines[3] + "\n";
}

// Parsing `text` fails with a message holding every one of `needles`.
void expect_refused(const std::string &text, std::initializer_list<std::string> needles) {
  auto parsed = parse_screen_file(text);
  ASSERT_FALSE(parsed.ok()) << "accepted:\n" << text;
  for (const auto &n : needles)
    EXPECT_NE(parsed.message().find(n), std::string::npos) << "'" << n << "' not in: " << parsed.message();
}

TEST(LcdScreenFile, ParsesTheContractsFormat) {
  auto parsed = parse_screen_file(kGood);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  EXPECT_EQ(parsed->version, 7u);
  EXPECT_EQ(parsed->image, "board-0.png");
  const double want[9] = {1.5, 0.1, 100, -0.2, 1.4, 50, 1e-05, -2e-05, 1};
  for (int k = 0; k < 9; ++k)
    EXPECT_EQ(parsed->homography.m[std::size_t(k)], want[k]) << k;
}

TEST(LcdScreenFile, AcceptsCrlfTrailingBlankLinesAndNoFinalNewline) {
  std::string crlf = kGood;
  for (std::size_t p = crlf.find('\n'); p != std::string::npos; p = crlf.find('\n', p + 2))
    crlf.replace(p, 1, "\r\n");
  EXPECT_TRUE(parse_screen_file(crlf).ok()) << parse_screen_file(crlf).message();
  EXPECT_TRUE(parse_screen_file(kGood + "\n\n").ok());
  EXPECT_TRUE(parse_screen_file(kGood.substr(0, kGood.size() - 1)).ok());
  EXPECT_EQ(parse_screen_file("polard-lcd-screen 1\nversion 18446744073709551615\nimage a.png\nhomography 1 0 0 0 1 0 0 "
                              "0 1\n")
                ->version,
            18446744073709551615ull);
}

TEST(LcdScreenFile, RefusesAMissingOrWrongHeader) {
  expect_refused("", {"line 1 (header)", "missing"});
  expect_refused(with_line(1, "polard-lcd-screen 2"), {"line 1 (header)", "'polard-lcd-screen 2'"});
  expect_refused(with_line(1, "polard-screen 1"), {"line 1 (header)", "polard-screen 1"});
  expect_refused(with_line(1, "polard-lcd-screen"), {"line 1 (header)"});
}

TEST(LcdScreenFile, RefusesMissingLines) {
  expect_refused("polard-lcd-screen 1\n", {"line 2 (version)", "missing"});
  expect_refused("polard-lcd-screen 1\nversion 1\n", {"line 3 (image)", "missing"});
  expect_refused("polard-lcd-screen 1\nversion 1\nimage a.png\n", {"line 4 (homography)", "missing"});
  expect_refused(kGood + "extra words\n", {"line 5", "extra words"});
}

TEST(LcdScreenFile, RefusesABadVersion) {
  expect_refused(with_line(2, "version -3"), {"line 2 (version)", "'-3'", "unsigned integer"});
  expect_refused(with_line(2, "version 1.5"), {"line 2 (version)", "'1.5'"});
  expect_refused(with_line(2, "version 18446744073709551616"), {"line 2 (version)", "18446744073709551616"});
  expect_refused(with_line(2, "version"), {"line 2 (version)"});
  expect_refused(with_line(2, "version 1 2"), {"line 2 (version)", "version 1 2"});
  expect_refused(with_line(2, "revision 1"), {"line 2 (version)", "revision 1"});
}

TEST(LcdScreenFile, RefusesAnImageNameThatIsNotAPlainFileName) {
  expect_refused(with_line(3, "image ../etc/passwd"), {"line 3 (image)", "../etc/passwd"});
  expect_refused(with_line(3, "image sub/a.png"), {"line 3 (image)", "sub/a.png", "[A-Za-z0-9._-]"});
  expect_refused(with_line(3, "image .hidden.png"), {"line 3 (image)", ".hidden.png", "dot"});
  expect_refused(with_line(3, "image a b.png"), {"line 3 (image)"});
  expect_refused(with_line(3, "image"), {"line 3 (image)"});
  expect_refused(with_line(3, "image a$.png"), {"line 3 (image)", "a$.png"});
  expect_refused(with_line(3, "picture a.png"), {"line 3 (image)", "picture a.png"});
  expect_refused(with_line(3, "image " + std::string(256, 'a')), {"line 3 (image)", "255"});
  EXPECT_TRUE(check_image_name("Board_0-v2.png").ok());
}

TEST(LcdScreenFile, RefusesAHomographyThatIsNotNineFiniteNumbers) {
  expect_refused(with_line(4, "homography 1 0 0 0 1 0 0 0"), {"line 4 (homography)", "has 8 numbers", "9"});
  expect_refused(with_line(4, "homography 1 0 0 0 1 0 0 0 1 1"), {"line 4 (homography)", "has 10 numbers"});
  expect_refused(with_line(4, "homography 1 0 0 0 1 0 0 0 nan"), {"line 4 (homography)", "element 9", "'nan'"});
  expect_refused(with_line(4, "homography 1 0 inf 0 1 0 0 0 1"), {"line 4 (homography)", "element 3", "'inf'"});
  expect_refused(with_line(4, "homography 1 0 0 0 1e999 0 0 0 1"), {"line 4 (homography)", "element 5", "1e999"});
  expect_refused(with_line(4, "homography 1 0 0 0 one 0 0 0 1"), {"line 4 (homography)", "element 5", "'one'"});
  expect_refused(with_line(4, "matrix 1 0 0 0 1 0 0 0 1"), {"line 4 (homography)", "matrix"});
}

TEST(LcdScreenFile, RefusesASingularHomography) {
  expect_refused(with_line(4, "homography 1 2 3 2 4 6 0 0 1"), {"line 4 (homography)", "singular"});
  expect_refused(with_line(4, "homography 0 0 0 0 0 0 0 0 0"), {"line 4 (homography)", "singular"});
  // Scale does not matter: a tiny but well-conditioned matrix is fine.
  EXPECT_TRUE(parse_screen_file(with_line(4, "homography 1e-9 0 1e-6 0 1e-9 1e-6 0 0 1e-9")).ok());
}

TEST(LcdScreenFile, RefusesAnOversizedFile) {
  expect_refused(kGood + std::string(kMaxScreenFileBytes, ' '), {"bytes", std::to_string(kMaxScreenFileBytes)});
}

TEST(LcdScreenFile, RefusesHostileBytesWithoutEchoingThem) {
  auto parsed = parse_screen_file(std::string("polard-lcd-screen 1\nversion \x01\x7f\xff\n", 31));
  ASSERT_FALSE(parsed.ok());
  for (char c : parsed.message())
    EXPECT_TRUE(c >= 0x20 && c < 0x7f) << int(c);
}

ScreenFile file_for(const std::string &image, const std::string &homography = "1 0 0 0 1 0 0 0 1") {
  auto parsed = parse_screen_file("polard-lcd-screen 1\nversion 1\nimage " + image + "\nhomography " + homography + "\n");
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return parsed.ok() ? parsed.value() : ScreenFile{};
}

TEST(LcdScreenImage, LoadsGrey8And16BitAsZeroToOne) {
  const auto dir = fresh_directory();
  cv::Mat g8(3, 5, CV_8UC1, cv::Scalar(0));
  g8.at<std::uint8_t>(1, 2) = 255;
  g8.at<std::uint8_t>(2, 4) = 51;
  write_png(dir / "g8.png", g8);
  auto s8 = load_screen_state(dir.string(), file_for("g8.png"));
  ASSERT_TRUE(s8.ok()) << s8.message();
  EXPECT_EQ((*s8)->image.width(), 5);
  EXPECT_EQ((*s8)->image.height(), 3);
  EXPECT_EQ((*s8)->image.at(2, 1), 1.0f);
  EXPECT_FLOAT_EQ((*s8)->image.at(4, 2), 0.2f);
  EXPECT_EQ((*s8)->image.at(0, 0), 0.0f);

  cv::Mat g16(2, 2, CV_16UC1, cv::Scalar(0));
  g16.at<std::uint16_t>(0, 1) = 65535;
  g16.at<std::uint16_t>(1, 0) = 13107;
  write_png(dir / "g16.png", g16);
  auto s16 = load_screen_state(dir.string(), file_for("g16.png"));
  ASSERT_TRUE(s16.ok()) << s16.message();
  EXPECT_EQ((*s16)->image.at(1, 0), 1.0f);
  EXPECT_FLOAT_EQ((*s16)->image.at(0, 1), 0.2f);
}

TEST(LcdScreenImage, RefusesMissingColourDeepLargeAndNonImageFiles) {
  const auto dir = fresh_directory();
  auto refused = [&](const std::string &name, const std::string &needle) {
    auto state = load_screen_state(dir.string(), file_for(name));
    ASSERT_FALSE(state.ok()) << name;
    EXPECT_NE(state.message().find(needle), std::string::npos) << state.message();
    EXPECT_NE(state.message().find(name), std::string::npos) << state.message();
  };
  refused("missing.png", "missing.png");
  write_png(dir / "colour.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  refused("colour.png", "channels");
  write_png(dir / "float.tiff", cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5)));
  refused("float.tiff", "32 bits per sample; 8 or 16");
  write_png(dir / "wide.png", cv::Mat(1, kMaxScreenSide + 1, CV_8UC1, cv::Scalar(0)));
  refused("wide.png", "at most 8192");
  write_png(dir / "tall.png", cv::Mat(kMaxScreenSide + 1, 1, CV_8UC1, cv::Scalar(0)));
  refused("tall.png", "at most 8192");
  std::vector<int> bilevel = {cv::IMWRITE_PNG_BILEVEL, 1};
  ASSERT_TRUE(cv::imwrite((dir / "bits1.png").string(), cv::Mat(4, 8, CV_8UC1, cv::Scalar(255)), bilevel));
  refused("bits1.png", "1 bits per sample");
  write_text(dir / "text.png", "this is not a PNG file at all");
  refused("text.png", "text.png");
  std::filesystem::create_directories(dir / "folder.png");
  refused("folder.png", "folder.png");
}

TEST(LcdScreenImage, RefusesAScreenAcrossTheHorizon) {
  const auto dir = fresh_directory();
  write_png(dir / "a.png", cv::Mat(100, 100, CV_8UC1, cv::Scalar(128)));
  // w = 1 - 0.02 u: zero at u = 50, inside the 100-pixel screen.
  auto state = load_screen_state(dir.string(), file_for("a.png", "1 0 0 0 1 0 -0.02 0 1"));
  ASSERT_FALSE(state.ok());
  EXPECT_NE(state.message().find("horizon"), std::string::npos) << state.message();
  // Negated, the same screen is fine: w keeps one sign (negative) over the screen.
  auto negated = load_screen_state(dir.string(), file_for("a.png", "-1 0 -5 0 -1 -5 -0.001 0 -1"));
  ASSERT_TRUE(negated.ok()) << negated.message();
  EXPECT_EQ((*negated)->front_sign, -1.0);
}

TEST(LcdShownFile, IsWrittenWholeThroughARename) {
  const auto dir = fresh_directory();
  ASSERT_TRUE(write_shown_file(dir.string(), 12, 65535).ok());
  EXPECT_EQ(test::read_text(dir / "shown.txt"), "polard-lcd-shown 1\nversion 12\nframe_id 65535\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "shown.txt.tmp"));
  ASSERT_TRUE(write_shown_file(dir.string(), 13, 2).ok());
  EXPECT_EQ(test::read_text(dir / "shown.txt"), "polard-lcd-shown 1\nversion 13\nframe_id 2\n");
  EXPECT_FALSE(write_shown_file((dir / "nowhere").string(), 1, 1).ok());
}

} // namespace
} // namespace polar::scene
