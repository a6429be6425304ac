#include "core/pixel_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace polar {
namespace {

const PixelFormatInfo &format(std::string_view name) {
  auto found = find_pixel_format(name);
  EXPECT_TRUE(found.ok()) << found.message();
  return **found;
}

std::uint32_t max_code(const PixelFormatInfo &f) { return (1u << f.bits) - 1; }

// A random image of valid codes plus the codes themselves.
ImageF random_quantised(const PixelFormatInfo &f, int w, int h, std::uint32_t seed,
                        std::vector<std::uint32_t> &codes) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> dist(0, max_code(f));
  ImageF img(w, h);
  codes.resize(img.size());
  for (std::size_t i = 0; i < img.size(); ++i) {
    codes[i] = dist(rng);
    img.data()[i] = float(codes[i]) / float(max_code(f));
  }
  // Full-scale extremes must survive too (a 1x1 image keeps only full scale).
  codes[0] = 0;
  img.data()[0] = 0.f;
  codes[img.size() - 1] = max_code(f);
  img.data()[img.size() - 1] = 1.f;
  return img;
}

void expect_decodes_to_codes(const PixelFormatInfo &f, const ImageF &decoded,
                             const std::vector<std::uint32_t> &codes) {
  const double max = max_code(f);
  for (std::size_t i = 0; i < codes.size(); ++i) {
    const float v = decoded.data()[i];
    ASSERT_GE(v, 0.f);
    ASSERT_LE(v, 1.f);
    ASSERT_EQ(std::lround(double(v) * max), long(codes[i])) << f.name << " pixel " << i;
    ASSERT_NEAR(v, double(codes[i]) / max, 1e-7) << f.name << " pixel " << i;
  }
}

TEST(PixelFormat, EveryFormatRoundTripsAtOddAndEvenSizes) {
  std::vector<std::pair<int, int>> sizes = {{7, 3}, {5, 5}, {2, 2}, {2448, 2}, {33, 17}, {1, 9}};
  for (int w = 1; w <= 13; ++w) // every pixel count mod 4, around the 8-byte-word fast path's end
    sizes.push_back({w, 1});
  std::uint32_t seed = 1;
  for (const PixelFormatInfo &f : supported_pixel_formats()) {
    for (auto [w, h] : sizes) {
      SCOPED_TRACE(std::string(f.name) + " " + std::to_string(w) + "x" + std::to_string(h));
      std::vector<std::uint32_t> codes;
      const ImageF input = random_quantised(f, w, h, seed++, codes);

      std::vector<std::uint8_t> bytes;
      encode_mosaic(f, input, bytes);
      ASSERT_EQ(bytes.size(), image_bytes(f, w, h));

      ImageF decoded;
      ASSERT_TRUE(decode_mosaic(f, bytes, w, h, decoded).ok());
      ASSERT_EQ(decoded.width(), w);
      ASSERT_EQ(decoded.height(), h);
      expect_decodes_to_codes(f, decoded, codes);
      if (decoded.size() > 1) {
        EXPECT_EQ(decoded.data()[0], 0.f);
      }
      EXPECT_EQ(decoded.data()[decoded.size() - 1], 1.f);

      // Re-encoding the decoded image reproduces the bytes exactly.
      std::vector<std::uint8_t> again;
      encode_mosaic(f, decoded, again);
      EXPECT_EQ(again, bytes);
    }
  }
}

TEST(PixelFormat, ImageBytesFollowsTheLayout) {
  EXPECT_EQ(image_bytes(format("Mono8"), 7, 3), 21u);
  EXPECT_EQ(image_bytes(format("Mono12"), 7, 3), 42u);
  EXPECT_EQ(image_bytes(format("Mono16"), 2448, 2048), 2448u * 2048u * 2u);
  // Continuous bit stream over the whole image, rounded up once at the end.
  EXPECT_EQ(image_bytes(format("Mono10p"), 7, 3), 27u); // 210 bits = 26.25 bytes
  EXPECT_EQ(image_bytes(format("Mono10p"), 1, 1), 2u);
  EXPECT_EQ(image_bytes(format("Mono10p"), 4, 1), 5u);
  EXPECT_EQ(image_bytes(format("Mono12p"), 7, 3), 32u); // 252 bits = 31.5 bytes
  EXPECT_EQ(image_bytes(format("Mono12p"), 1, 1), 2u);
  EXPECT_EQ(image_bytes(format("Mono12Packed"), 5, 5), 38u); // 300 bits = 37.5 bytes
  EXPECT_EQ(image_bytes(format("Mono12p"), 2448, 2048), 2448u * 2048u * 3u / 2u);
  EXPECT_EQ(image_bytes(format("Mono8"), 0, 5), 0u);
}

std::vector<float> decode_bytes(std::string_view name, const std::vector<std::uint8_t> &bytes, int w, int h = 1) {
  ImageF out;
  const Status s = decode_mosaic(format(name), bytes, w, h, out);
  EXPECT_TRUE(s.ok()) << s.message();
  return {out.data(), out.data() + out.size()};
}

std::vector<std::uint8_t> encode_codes(std::string_view name, const std::vector<std::uint32_t> &codes) {
  const PixelFormatInfo &f = format(name);
  ImageF img(int(codes.size()), 1);
  for (std::size_t i = 0; i < codes.size(); ++i)
    img.data()[i] = float(codes[i]) / float(max_code(f));
  std::vector<std::uint8_t> bytes;
  encode_mosaic(f, img, bytes);
  return bytes;
}

std::vector<float> normalised(const std::vector<std::uint32_t> &codes, int bits) {
  std::vector<float> v;
  for (std::uint32_t c : codes)
    v.push_back(float(c) / float((1u << bits) - 1));
  return v;
}

void expect_values(const std::vector<float> &got, const std::vector<float> &want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_NEAR(got[i], want[i], 1e-7) << "pixel " << i;
}

// Hand-computed from PFNC Mono10p: pixel i occupies stream bits [10i, 10i+10), stream bit k
// is bit k%8 of byte k/8.
//   p = 0x3FF, 0x001, 0x2AA, 0x155
//   byte0 = p0[7:0]                     = 0xFF
//   byte1 = p1[5:0]<<2 | p0[9:8]        = 0x04 | 0x03 = 0x07
//   byte2 = p2[3:0]<<4 | p1[9:6]        = 0xA0 | 0x00 = 0xA0
//   byte3 = p3[1:0]<<6 | p2[9:4]        = 0x40 | 0x2A = 0x6A
//   byte4 = p3[9:2]                     = 0x55
// A fifth pixel 0x123 starts a new group: byte5 = 0x23, byte6 = 0x01 (bits 2..7 unused).
TEST(PixelFormat, Mono10pKnownBytes) {
  const std::vector<std::uint32_t> codes = {0x3FF, 0x001, 0x2AA, 0x155, 0x123};
  const std::vector<std::uint8_t> bytes = {0xFF, 0x07, 0xA0, 0x6A, 0x55, 0x23, 0x01};
  EXPECT_EQ(encode_codes("Mono10p", codes), bytes);
  expect_values(decode_bytes("Mono10p", bytes, 5), normalised(codes, 10));
}

// Mono12p: p = 0xABC, 0x123 -> byte0 = 0xBC, byte1 = p1[3:0]<<4 | p0[11:8] = 0x3A, byte2 = 0x12.
// A third pixel 0xFED: byte3 = 0xED, byte4 = 0x0F (high nibble unused).
TEST(PixelFormat, Mono12pKnownBytes) {
  const std::vector<std::uint32_t> codes = {0xABC, 0x123, 0xFED};
  const std::vector<std::uint8_t> bytes = {0xBC, 0x3A, 0x12, 0xED, 0x0F};
  EXPECT_EQ(encode_codes("Mono12p", codes), bytes);
  expect_values(decode_bytes("Mono12p", bytes, 3), normalised(codes, 12));
}

// GigE Vision Mono12Packed: p = 0xABC, 0x123 -> byte0 = p0[11:4] = 0xAB,
// byte1 = p1[3:0]<<4 | p0[3:0] = 0x3C, byte2 = p1[11:4] = 0x12.
// A third pixel 0xFED: byte3 = 0xFE, byte4 = 0x0D.
TEST(PixelFormat, Mono12PackedKnownBytes) {
  const std::vector<std::uint32_t> codes = {0xABC, 0x123, 0xFED};
  const std::vector<std::uint8_t> bytes = {0xAB, 0x3C, 0x12, 0xFE, 0x0D};
  EXPECT_EQ(encode_codes("Mono12Packed", codes), bytes);
  expect_values(decode_bytes("Mono12Packed", bytes, 3), normalised(codes, 12));
}

// 16-bit containers are little-endian whatever the host.
TEST(PixelFormat, U16ContainersAreLittleEndian) {
  const std::vector<std::uint32_t> codes = {0x1234, 0xFF00, 0x0001};
  const std::vector<std::uint8_t> bytes = {0x34, 0x12, 0x00, 0xFF, 0x01, 0x00};
  EXPECT_EQ(encode_codes("Mono16", codes), bytes);
  expect_values(decode_bytes("Mono16", bytes, 3), normalised(codes, 16));

  const std::vector<std::uint8_t> mono12 = {0xFF, 0x0F, 0x00, 0x08};
  expect_values(decode_bytes("Mono12", mono12, 2), {1.f, float(0x800) / 4095.f});
  const std::vector<std::uint8_t> mono10 = {0xFF, 0x03, 0x00, 0x02};
  expect_values(decode_bytes("Mono10", mono10, 2), {1.f, float(0x200) / 1023.f});
}

TEST(PixelFormat, Mono8KnownBytes) {
  expect_values(decode_bytes("Mono8", {0, 1, 128, 255}, 4), {0.f, 1.f / 255.f, 128.f / 255.f, 1.f});
}

TEST(PixelFormat, OutOfRangeContainerValuesClampToFullScale) {
  // 5000 > 4095: a camera glitch, must not leave [0,1].
  const std::vector<std::uint8_t> mono12 = {0x88, 0x13, 0xFF, 0xFF, 0x00, 0x10};
  const std::vector<float> got = decode_bytes("Mono12", mono12, 3);
  expect_values(got, {1.f, 1.f, 1.f});
  const std::vector<std::uint8_t> mono10 = {0x00, 0x04, 0xFF, 0x03};
  expect_values(decode_bytes("Mono10", mono10, 2), {1.f, 1.f});
}

TEST(PixelFormat, EncodeClampsAndRoundsToNearest) {
  const PixelFormatInfo &f = format("Mono8");
  const float in[] = {-0.5f,        2.f,           NAN,           INFINITY,      -INFINITY,
                      0.4f / 255.f, 0.6f / 255.f, 100.49f / 255.f, 100.51f / 255.f};
  ImageF img(int(std::size(in)), 1);
  std::copy(std::begin(in), std::end(in), img.data());
  std::vector<std::uint8_t> bytes;
  encode_mosaic(f, img, bytes);
  EXPECT_EQ(bytes, (std::vector<std::uint8_t>{0, 255, 0, 255, 0, 0, 1, 100, 101}));

  ImageF wide(3, 1);
  wide.data()[0] = 1.5f;
  wide.data()[1] = 0.5f;
  wide.data()[2] = -1.f;
  encode_mosaic(format("Mono12p"), wide, bytes);
  // 4095, round(2047.5) = 2048, 0
  EXPECT_EQ(bytes, (std::vector<std::uint8_t>{0xFF, 0x0F, 0x80, 0x00, 0x00}));
}

TEST(PixelFormat, UnknownFormatErrorListsAcceptedNames) {
  auto r = find_pixel_format("BayerRG8");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("BayerRG8"), std::string::npos) << r.message();
  for (const PixelFormatInfo &f : supported_pixel_formats())
    EXPECT_NE(r.message().find(std::string(f.name)), std::string::npos) << f.name << ": " << r.message();
  // Names are exact and case-sensitive, as GenICam spells them.
  EXPECT_FALSE(find_pixel_format("mono12p").ok());
  EXPECT_FALSE(find_pixel_format("Mono12p ").ok());
  EXPECT_FALSE(find_pixel_format("").ok());
}

TEST(PixelFormat, NamesListMatchesSupportedFormats) {
  const std::string names = supported_pixel_format_names();
  for (const PixelFormatInfo &f : supported_pixel_formats())
    EXPECT_NE(names.find(std::string(f.name)), std::string::npos) << f.name;
}

TEST(PixelFormat, ShortBufferIsAnErrorWithExpectedAndActualSize) {
  const PixelFormatInfo &f = format("Mono12p");
  std::vector<std::uint8_t> bytes(31); // 7x3 needs 32
  ImageF out;
  const Status s = decode_mosaic(f, bytes, 7, 3, out);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("32"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("31"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("Mono12p"), std::string::npos) << s.message();
  bytes.resize(32);
  EXPECT_TRUE(decode_mosaic(f, bytes, 7, 3, out).ok());
  // A longer buffer (trailing padding) is fine.
  bytes.resize(100);
  EXPECT_TRUE(decode_mosaic(f, bytes, 7, 3, out).ok());
}

TEST(PixelFormat, InvalidSizesAreErrors) {
  const PixelFormatInfo &f = format("Mono8");
  std::vector<std::uint8_t> bytes(16);
  ImageF out;
  for (auto [w, h] : std::vector<std::pair<int, int>>{{0, 1}, {1, 0}, {-4, 4}, {4, -4}, {65537, 1}, {1, 65537}}) {
    const Status s = decode_mosaic(f, bytes, w, h, out);
    EXPECT_FALSE(s.ok()) << w << "x" << h;
    EXPECT_NE(s.message().find(std::to_string(w)), std::string::npos) << s.message();
  }
  // Huge but within the per-side limit: must be a short-buffer error, not an overflow.
  const Status huge = decode_mosaic(format("Mono16"), bytes, 65536, 65536, out);
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.message().find("8589934592"), std::string::npos) << huge.message();
}

TEST(PixelFormat, VendorNamesResolveToTheirLayout) {
  struct Expected {
    PixelLayout layout;
    int bits;
    bool polarized;
  };
  const std::map<std::string, Expected> expected = {
      {"Mono8", {PixelLayout::U8, 8, false}},
      {"Mono10", {PixelLayout::U16, 10, false}},
      {"Mono12", {PixelLayout::U16, 12, false}},
      {"Mono16", {PixelLayout::U16, 16, false}},
      {"Mono10p", {PixelLayout::Packed10Lsb, 10, false}},
      {"Mono12p", {PixelLayout::Packed12Lsb, 12, false}},
      {"Mono12Packed", {PixelLayout::Packed12GigE, 12, false}},
      {"PolarizeMono8", {PixelLayout::U8, 8, true}},
      {"PolarizeMono12", {PixelLayout::U16, 12, true}},
      {"PolarizeMono12p", {PixelLayout::Packed12Lsb, 12, true}},
      {"PolarizeMono12Packed", {PixelLayout::Packed12GigE, 12, true}},
      {"PolarizeMono16", {PixelLayout::U16, 16, true}},
      {"PolarizedMono8", {PixelLayout::U8, 8, true}},
      {"PolarizedMono12Packed", {PixelLayout::Packed12GigE, 12, true}},
      {"PolarizedMono16", {PixelLayout::U16, 16, true}},
      {"Polarized8", {PixelLayout::U8, 8, true}},
      {"Polarized12p", {PixelLayout::Packed12Lsb, 12, true}},
      {"Polarized16", {PixelLayout::U16, 16, true}},
  };
  EXPECT_EQ(supported_pixel_formats().size(), expected.size());
  for (const auto &[name, want] : expected) {
    auto r = find_pixel_format(name);
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_EQ((*r)->name, name);
    EXPECT_EQ((*r)->layout, want.layout) << name;
    EXPECT_EQ((*r)->bits, want.bits) << name;
    EXPECT_EQ((*r)->polarized, want.polarized) << name;
  }
}

TEST(PixelFormat, PolarizedCodesDecodeLikeTheirMonoCounterpart) {
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"PolarizeMono12p", "Mono12p"}, {"PolarizedMono12Packed", "Mono12Packed"},
      {"Polarized12p", "Mono12p"},    {"PolarizeMono12", "Mono12"},
      {"Polarized16", "Mono16"},      {"PolarizeMono8", "Mono8"}};
  std::mt19937 rng(7);
  std::vector<std::uint8_t> bytes(64);
  for (auto &b : bytes)
    b = std::uint8_t(rng());
  for (const auto &[vendor, mono] : pairs)
    EXPECT_EQ(decode_bytes(vendor, bytes, 5, 3), decode_bytes(mono, bytes, 5, 3)) << vendor;
}

TEST(PixelFormat, DecodeReusesAndResizesOutput) {
  const PixelFormatInfo &f = format("Mono10p");
  std::vector<std::uint32_t> codes;
  std::vector<std::uint8_t> bytes;
  ImageF out(100, 100, 0.5f);
  const ImageF small = random_quantised(f, 5, 3, 99, codes);
  encode_mosaic(f, small, bytes);
  ASSERT_TRUE(decode_mosaic(f, bytes, 5, 3, out).ok());
  EXPECT_EQ(out.width(), 5);
  EXPECT_EQ(out.height(), 3);
  expect_decodes_to_codes(f, out, codes);
}

} // namespace
} // namespace polar
