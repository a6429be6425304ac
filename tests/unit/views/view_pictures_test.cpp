// The views' names and their JPEG pictures: size, and the colours of the mapping at known
// pixels (the same mapping as the PNG previews).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "views/preview_images.h"
#include "views/view_pictures.h"

namespace polar::views {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// 4 uniform 32x32 blocks side by side, values per block: wide enough that JPEG's 8x8 DCT
// keeps the middle of each block at its colour.
PolarPlanes blocks(std::array<float, 4> s0, std::array<float, 4> aolp, std::array<float, 4> dolp) {
  PolarPlanes p;
  p.resize(128, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 128; ++x) {
      p.s0.at(x, y) = s0[std::size_t(x / 32)];
      p.aolp.at(x, y) = aolp[std::size_t(x / 32)];
      p.dolp.at(x, y) = dolp[std::size_t(x / 32)];
      p.s1.at(x, y) = 0.0f;
      p.s2.at(x, y) = 0.0f;
    }
  return p;
}

cv::Mat decode(const std::vector<std::uint8_t> &bytes) {
  return cv::imdecode(bytes, cv::IMREAD_COLOR); // BGR, grey expanded to three channels
}

// The BGR colour in the middle of block `b`.
cv::Vec3b middle(const cv::Mat &m, int b) { return m.at<cv::Vec3b>(16, b * 32 + 16); }

void expect_near(cv::Vec3b got, cv::Vec3b want, int tolerance, const char *what) {
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(int(got[c]), int(want[c]), tolerance)
        << what << ": BGR (" << int(got[0]) << "," << int(got[1]) << "," << int(got[2]) << ") want ("
        << int(want[0]) << "," << int(want[1]) << "," << int(want[2]) << ")";
}

TEST(ViewPictures, NamesRoundTrip) {
  for (View v : kAllViews) {
    auto parsed = parse_view(view_name(v));
    ASSERT_TRUE(parsed.has_value()) << view_name(v);
    EXPECT_EQ(*parsed, v);
  }
  EXPECT_STREQ(view_name(View::Composite), "composite");
  EXPECT_STREQ(view_name(View::Intensity), "intensity");
  EXPECT_STREQ(view_name(View::Aolp), "aolp");
  EXPECT_STREQ(view_name(View::Dolp), "dolp");
  for (const char *bad : {"", "Composite", "AOLP", "dolp ", "s0", "composite\n"})
    EXPECT_FALSE(parse_view(bad).has_value()) << "'" << bad << "'";
}

TEST(ViewPictures, JpegHasThePlanesSize) {
  const PolarPlanes p = blocks({1, 1, 1, 1}, {0, 0, 0, 0}, {0.5f, 0.5f, 0.5f, 0.5f});
  for (View v : kAllViews) {
    auto jpeg = encode_view_jpeg(p, v, 90);
    ASSERT_TRUE(jpeg.ok()) << view_name(v) << ": " << jpeg.message();
    ASSERT_GT(jpeg->size(), 2u);
    EXPECT_EQ((*jpeg)[0], 0xFF); // SOI
    EXPECT_EQ((*jpeg)[1], 0xD8);
    const cv::Mat m = decode(*jpeg);
    EXPECT_EQ(m.cols, 128) << view_name(v);
    EXPECT_EQ(m.rows, 32) << view_name(v);
  }
}

TEST(ViewPictures, AolpIsTheHueWheelFromMinus90) {
  // -90° red, -45° yellow-green (hue 90°), 0° cyan (hue 180°), 45° violet (hue 270°).
  const PolarPlanes p = blocks({1, 1, 1, 1}, {-kPi / 2, -kPi / 4, 0, kPi / 4}, {1, 1, 1, 1});
  auto jpeg = encode_view_jpeg(p, View::Aolp, 95);
  ASSERT_TRUE(jpeg.ok()) << jpeg.message();
  const cv::Mat m = decode(*jpeg);
  expect_near(middle(m, 0), {0, 0, 255}, 12, "aolp -90° red");
  expect_near(middle(m, 1), {0, 255, 128}, 12, "aolp -45° yellow-green");
  expect_near(middle(m, 2), {255, 255, 0}, 12, "aolp 0° cyan");
  expect_near(middle(m, 3), {255, 0, 128}, 12, "aolp 45° violet");
}

TEST(ViewPictures, DolpIsViridis) {
  const PolarPlanes p = blocks({1, 1, 1, 1}, {0, 0, 0, 0}, {0, 0.5f, 1, 1});
  auto jpeg = encode_view_jpeg(p, View::Dolp, 95);
  ASSERT_TRUE(jpeg.ok()) << jpeg.message();
  const cv::Mat m = decode(*jpeg);
  expect_near(middle(m, 0), {84, 1, 68}, 12, "dolp 0: viridis dark purple");
  expect_near(middle(m, 1), {140, 145, 33}, 12, "dolp 0.5: viridis teal");
  expect_near(middle(m, 2), {37, 231, 253}, 12, "dolp 1: viridis yellow");
}

TEST(ViewPictures, IntensityIsGreyStretched) {
  // The 99.5th percentile (the two bright blocks' 2.0) is white; 1.0 is half grey.
  const PolarPlanes p = blocks({0, 1, 2, 2}, {0, 0, 0, 0}, {0, 0, 0, 0});
  auto jpeg = encode_view_jpeg(p, View::Intensity, 95);
  ASSERT_TRUE(jpeg.ok()) << jpeg.message();
  const cv::Mat m = decode(*jpeg);
  expect_near(middle(m, 0), {0, 0, 0}, 6, "s0 0: black");
  expect_near(middle(m, 1), {128, 128, 128}, 6, "s0 half: grey");
  expect_near(middle(m, 2), {255, 255, 255}, 6, "s0 top: white");
}

TEST(ViewPictures, CompositeIsGreyWhereDolpIsZero) {
  // DoLP 0 has no saturation whatever AoLP says: grey at the intensity's value.
  const PolarPlanes p = blocks({1, 2, 2, 2}, {0.7f, -1.2f, -kPi / 2, 0}, {0, 0, 1, 1});
  auto jpeg = encode_view_jpeg(p, View::Composite, 95);
  ASSERT_TRUE(jpeg.ok()) << jpeg.message();
  const cv::Mat m = decode(*jpeg);
  expect_near(middle(m, 0), {128, 128, 128}, 8, "dolp 0, half intensity: grey");
  expect_near(middle(m, 1), {255, 255, 255}, 8, "dolp 0, full intensity: white");
  expect_near(middle(m, 2), {0, 0, 255}, 12, "dolp 1, aolp -90°: red");
  expect_near(middle(m, 3), {255, 255, 0}, 12, "dolp 1, aolp 0°: cyan");
}

// The JPEG and the PNG preview of a view come from one colour mapping.
TEST(ViewPictures, JpegMatchesThePngPreview) {
  const PolarPlanes p = blocks({0.3f, 1.1f, 1.7f, 2.0f}, {-1.0f, 0.2f, 1.3f, -0.4f}, {0.1f, 0.4f, 0.7f, 0.9f});
  auto previews = encode_previews(p);
  ASSERT_TRUE(previews.ok()) << previews.message();
  const std::pair<const char *, View> names[] = {
      {"intensity.png", View::Intensity}, {"aolp.png", View::Aolp}, {"dolp.png", View::Dolp}, {"composite.png", View::Composite}};
  for (const auto &[file, view] : names) {
    const std::vector<std::uint8_t> *png = nullptr;
    for (const auto &[name, bytes] : *previews)
      if (name == file)
        png = &bytes;
    ASSERT_NE(png, nullptr) << file;
    auto jpeg = encode_view_jpeg(p, view, 95);
    ASSERT_TRUE(jpeg.ok()) << jpeg.message();
    const cv::Mat a = decode(*png), b = decode(*jpeg);
    for (int block = 0; block < 4; ++block)
      expect_near(middle(b, block), middle(a, block), 10, file);
  }
}

TEST(ViewPictures, MissingPlanesAndBadQualityAreNamed) {
  PolarPlanes p = blocks({1, 1, 1, 1}, {0, 0, 0, 0}, {0, 0, 0, 0});
  auto bad_quality = encode_view_jpeg(p, View::Intensity, 0);
  ASSERT_FALSE(bad_quality.ok());
  EXPECT_NE(bad_quality.message().find("1..100"), std::string::npos) << bad_quality.message();
  EXPECT_FALSE(encode_view_jpeg(p, View::Intensity, 101).ok());

  PolarPlanes no_dolp = p;
  no_dolp.dolp = ImageF();
  auto composite = encode_view_jpeg(no_dolp, View::Composite, 80);
  ASSERT_FALSE(composite.ok());
  EXPECT_NE(composite.message().find("dolp"), std::string::npos) << composite.message();
  EXPECT_TRUE(encode_view_jpeg(no_dolp, View::Aolp, 80).ok()) << "aolp needs no dolp";
  EXPECT_FALSE(encode_view_jpeg(no_dolp, View::Dolp, 80).ok());
  EXPECT_FALSE(encode_previews(no_dolp).ok());

  PolarPlanes mismatched = p;
  mismatched.aolp = ImageF(64, 32, 0.0f);
  auto sized = encode_view_jpeg(mismatched, View::Composite, 80);
  ASSERT_FALSE(sized.ok());
  EXPECT_NE(sized.message().find("aolp is 64x32"), std::string::npos) << sized.message();
}

} // namespace
} // namespace polar::views
