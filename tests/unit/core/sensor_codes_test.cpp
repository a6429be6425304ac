#include "core/sensor_codes.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "core/pixel_format.h"

namespace polar {
namespace {

std::vector<std::uint16_t> random_codes(int bits, std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> dist(0, (1u << bits) - 1);
  std::vector<std::uint16_t> codes(n);
  for (auto &c : codes)
    c = std::uint16_t(dist(rng));
  codes.front() = 0;
  codes.back() = std::uint16_t((1u << bits) - 1);
  return codes;
}

// Every format, sizes whose pixel counts leave 0..3 pixels in a packed format's last group.
TEST(SensorCodes, RoundTripAndAgreeWithDecodeMosaicForEveryFormat) {
  const int sizes[][2] = {{1, 1}, {3, 1}, {5, 3}, {7, 2}, {64, 48}, {33, 17}};
  std::uint32_t seed = 19;
  for (const PixelFormatInfo &f : supported_pixel_formats()) {
    for (const auto &size : sizes) {
      const int w = size[0], h = size[1];
      SCOPED_TRACE(std::string(f.name) + " " + std::to_string(w) + "x" + std::to_string(h));
      const auto codes = random_codes(f.bits, std::size_t(w) * h, seed++);
      std::vector<std::uint8_t> bytes;
      ASSERT_TRUE(encode_codes(f, codes, w, h, bytes).ok());
      ASSERT_EQ(bytes.size(), image_bytes(f, w, h));

      std::vector<std::uint16_t> back;
      ASSERT_TRUE(decode_codes(f, bytes, w, h, back).ok());
      EXPECT_EQ(back, codes);

      // The same bytes through the float path: code / (2^bits - 1), exactly.
      ImageF mosaic;
      ASSERT_TRUE(decode_mosaic(f, bytes, w, h, mosaic).ok());
      const float max = float((1u << f.bits) - 1);
      for (std::size_t i = 0; i < codes.size(); ++i)
        ASSERT_EQ(mosaic.data()[i], float(codes[i]) * (1.f / max)) << "pixel " << i;

      // And encode_mosaic of code / max gives the same bytes.
      ImageF normalised(w, h);
      for (std::size_t i = 0; i < codes.size(); ++i)
        normalised.data()[i] = float(codes[i]) / max;
      std::vector<std::uint8_t> from_floats;
      encode_mosaic(f, normalised, from_floats);
      EXPECT_EQ(from_floats, bytes);
    }
  }
}

TEST(SensorCodes, AContainerValueAboveTheRangeClampsLikeDecodeMosaic) {
  const PixelFormatInfo &f = **find_pixel_format("Mono12");
  const std::vector<std::uint8_t> bytes = {0xFF, 0xFF, 0x00, 0x10}; // 65535, 4096
  std::vector<std::uint16_t> codes;
  ASSERT_TRUE(decode_codes(f, bytes, 2, 1, codes).ok());
  EXPECT_EQ(codes, (std::vector<std::uint16_t>{4095, 4095}));
}

TEST(SensorCodes, ErrorsNameTheProblem) {
  const PixelFormatInfo &f = **find_pixel_format("Mono12p");
  std::vector<std::uint16_t> codes;
  std::vector<std::uint8_t> bytes(8);
  Status short_input = decode_codes(f, bytes, 4, 2, codes);
  ASSERT_FALSE(short_input.ok());
  EXPECT_NE(short_input.message().find("needs 12 bytes, got 8"), std::string::npos) << short_input.message();

  Status bad_size = decode_codes(f, bytes, 0, 2, codes);
  ASSERT_FALSE(bad_size.ok());
  EXPECT_NE(bad_size.message().find("1..65536"), std::string::npos) << bad_size.message();

  std::vector<std::uint16_t> too_big = {1, 2, 4096, 3};
  Status above = encode_codes(f, too_big, 4, 1, bytes);
  ASSERT_FALSE(above.ok());
  EXPECT_NE(above.message().find("code 4096 at pixel 2 is above 4095"), std::string::npos) << above.message();

  Status count = encode_codes(f, too_big, 3, 1, bytes);
  ASSERT_FALSE(count.ok());
  EXPECT_NE(count.message().find("needs 3 codes, got 4"), std::string::npos) << count.message();
}

} // namespace
} // namespace polar
