// The pieces of polarctl record's frame layout (client/recorded_frame.h): directory names,
// JSON strings, and the sensor codes recovered from a RAW plane in each dtype.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "recorded_frame.h"

namespace polarctl {
namespace {

template <typename T> zmq::message_t part_of(const std::vector<T> &values) {
  return zmq::message_t(values.data(), values.size() * sizeof(T));
}

polar::v1::PlaneDescriptor raw_descriptor(polar::v1::PlaneDtype dtype, int w, int h, double scale) {
  polar::v1::PlaneDescriptor d;
  d.set_kind(polar::v1::PLANE_KIND_RAW);
  d.set_dtype(dtype);
  d.set_width(std::uint32_t(w));
  d.set_height(std::uint32_t(h));
  d.set_scale(scale);
  return d;
}

polar::v1::FrameHeader header_with_bits(int bits) {
  polar::v1::FrameHeader h;
  h.set_pixel_bits(std::uint32_t(bits));
  return h;
}

TEST(RecordedFrame, NamesAreZeroPaddedToSixDigits) {
  EXPECT_EQ(recorded_frame_name(0), "frame000000");
  EXPECT_EQ(recorded_frame_name(1), "frame000001");
  EXPECT_EQ(recorded_frame_name(999999), "frame999999");
  EXPECT_EQ(recorded_frame_name(1234567), "frame1234567") << "wider numbers are not cut";
}

TEST(RecordedFrame, JsonStringsEscapeQuotesBackslashesAndControls) {
  EXPECT_EQ(json_string(""), "\"\"");
  EXPECT_EQ(json_string("PC-1/polar"), "\"PC-1/polar\"");
  EXPECT_EQ(json_string("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(json_string("line\nnext\t\x01"), "\"line\\u000anext\\u0009\\u0001\"");
  EXPECT_EQ(json_string("°C"), "\"°C\"") << "UTF-8 passes through";
}

TEST(RecordedFrame, U16CodesComeOutUnchanged) {
  const std::vector<std::uint16_t> codes = {0, 1, 2047, 4095, 100, 3000};
  auto raw = raw_codes(header_with_bits(12), raw_descriptor(polar::v1::PLANE_DTYPE_U16, 3, 2, 1.0 / 4095.0),
                       part_of(codes));
  ASSERT_TRUE(raw.ok()) << raw.message();
  EXPECT_EQ(raw->width, 3);
  EXPECT_EQ(raw->height, 2);
  EXPECT_EQ(raw->bits, 12);
  EXPECT_EQ(raw->codes, codes);
}

TEST(RecordedFrame, F32PlanesAreRoundedAndClampedToTheCodeRange) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> values = {0.0f, 0.5f, 1.0f, 2.0f, -1.0f, nan};
  auto raw =
      raw_codes(header_with_bits(8), raw_descriptor(polar::v1::PLANE_DTYPE_F32, 6, 1, 1.0), part_of(values));
  ASSERT_TRUE(raw.ok()) << raw.message();
  EXPECT_EQ(raw->codes, (std::vector<std::uint16_t>{0, 128, 255, 255, 0, 0}));
}

TEST(RecordedFrame, U8PlanesAreEightBitWhateverTheHeaderSays) {
  const std::vector<std::uint8_t> values = {0, 17, 255};
  auto raw = raw_codes(header_with_bits(12), raw_descriptor(polar::v1::PLANE_DTYPE_U8, 3, 1, 1.0 / 255.0),
                       part_of(values));
  ASSERT_TRUE(raw.ok()) << raw.message();
  EXPECT_EQ(raw->bits, 8);
  EXPECT_EQ(raw->codes, (std::vector<std::uint16_t>{0, 17, 255}));
}

TEST(RecordedFrame, MalformedPlanesAreErrorsThatSayWhy) {
  const std::vector<std::uint16_t> four = {1, 2, 3, 4};
  auto short_part =
      raw_codes(header_with_bits(12), raw_descriptor(polar::v1::PLANE_DTYPE_U16, 3, 2, 1.0), part_of(four));
  ASSERT_FALSE(short_part.ok());
  EXPECT_NE(short_part.message().find("8 bytes do not fit its descriptor (3x2"), std::string::npos)
      << short_part.message();

  auto empty = raw_codes(header_with_bits(12), raw_descriptor(polar::v1::PLANE_DTYPE_U16, 0, 0, 1.0),
                         part_of(std::vector<std::uint16_t>{}));
  EXPECT_FALSE(empty.ok()) << "an empty plane is not a frame";

  auto no_scale =
      raw_codes(header_with_bits(12), raw_descriptor(polar::v1::PLANE_DTYPE_U16, 2, 2, 0.0), part_of(four));
  ASSERT_FALSE(no_scale.ok());
  EXPECT_NE(no_scale.message().find("scale 0"), std::string::npos) << no_scale.message();

  for (int bits : {0, 17}) {
    auto bad_bits =
        raw_codes(header_with_bits(bits), raw_descriptor(polar::v1::PLANE_DTYPE_U16, 2, 2, 1.0), part_of(four));
    ASSERT_FALSE(bad_bits.ok()) << bits;
    EXPECT_NE(bad_bits.message().find("outside 1..16"), std::string::npos) << bad_bits.message();
  }
}

} // namespace
} // namespace polarctl
