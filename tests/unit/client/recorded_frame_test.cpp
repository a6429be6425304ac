// The pieces of polarctl record's frame layout (client/recorded_frame.h): directory names,
// JSON strings, and the sensor codes recovered from a RAW plane in each dtype.
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <sys/resource.h>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "core/image_header.h"
#include "core/mosaic_io.h"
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

// polarctl record --planes: a published plane part to float32 physical values.
polar::v1::PlaneDescriptor plane_descriptor(polar::v1::PlaneDtype dtype, std::uint32_t w, std::uint32_t h,
                                            double scale, double offset, std::size_t sample) {
  polar::v1::PlaneDescriptor d;
  d.set_kind(polar::v1::PLANE_KIND_AOLP);
  d.set_dtype(dtype);
  d.set_width(w);
  d.set_height(h);
  d.set_scale(scale);
  d.set_offset(offset);
  d.set_byte_size(std::uint64_t(w) * h * sample);
  return d;
}

TEST(RecordedFrame, PlaneValuesArePhysicalFloatsOfEveryDtype) {
  const std::vector<float> f32 = {0.5f, -1.25f, std::numeric_limits<float>::quiet_NaN(), 3.0f};
  auto same = plane_values("aolp", plane_descriptor(polar::v1::PLANE_DTYPE_F32, 2, 2, 1, 0, 4), part_of(f32));
  ASSERT_TRUE(same.ok()) << same.message();
  EXPECT_EQ(std::memcmp(same->data(), f32.data(), f32.size() * sizeof(float)), 0);
  auto scaled = plane_values("aolp", plane_descriptor(polar::v1::PLANE_DTYPE_F32, 4, 1, 2, 1, 4), part_of(f32));
  ASSERT_TRUE(scaled.ok()) << scaled.message();
  EXPECT_EQ((*scaled)[0], 2.0f);
  EXPECT_EQ((*scaled)[1], -1.5f);
  const double pi = 3.141592653589793;
  const std::vector<std::uint16_t> u16 = {0, 32768, 65535};
  auto angles = plane_values("aolp", plane_descriptor(polar::v1::PLANE_DTYPE_U16, 3, 1, pi / 65536, -pi / 2, 2),
                             part_of(u16));
  ASSERT_TRUE(angles.ok()) << angles.message();
  for (std::size_t i = 0; i < u16.size(); ++i)
    EXPECT_EQ((*angles)[i], float(u16[i] * (pi / 65536) - pi / 2)) << i;
  const std::vector<std::uint8_t> u8 = {0, 51, 255};
  auto dolp = plane_values("dolp", plane_descriptor(polar::v1::PLANE_DTYPE_U8, 1, 3, 1.0 / 255, 0, 1), part_of(u8));
  ASSERT_TRUE(dolp.ok()) << dolp.message();
  EXPECT_EQ((*dolp)[1], float(51.0 / 255));
  EXPECT_EQ((*dolp)[2], 1.0f);
}

TEST(RecordedFrame, HostilePlaneDescriptorsAreErrorsNamingThePlane) {
  const std::vector<std::uint16_t> four(4, 1);
  struct Case {
    polar::v1::PlaneDescriptor d;
    const char *says;
  };
  auto d = [](polar::v1::PlaneDtype t, std::uint32_t w, std::uint32_t h, double scale, std::size_t sample) {
    return plane_descriptor(t, w, h, scale, 0, sample);
  };
  auto wrong_byte_size = d(polar::v1::PLANE_DTYPE_U16, 2, 2, 1, 2);
  wrong_byte_size.set_byte_size(6);
  auto nan_offset = d(polar::v1::PLANE_DTYPE_U16, 2, 2, 1, 2);
  nan_offset.set_offset(std::numeric_limits<double>::quiet_NaN());
  const Case cases[] = {
      {d(polar::v1::PLANE_DTYPE_U16, 3, 2, 1, 2), "not 12"},          // the part is 8 bytes
      {wrong_byte_size, "byte_size 6"},
      {d(polar::v1::PLANE_DTYPE_U16, 0, 4, 1, 2), "empty"},
      {d(polar::v1::PLANE_DTYPE_U16, 0xffffffffu, 0xffffffffu, 1, 2), "more than the limit"}, // no overflow
      {d(polar::v1::PLANE_DTYPE_U16, 2, 2, 0, 2), "malformed"},
      {nan_offset, "malformed"},
      {d(polar::v1::PlaneDtype(77), 2, 2, 1, 2), "unknown dtype"},
  };
  for (const Case &c : cases) {
    auto v = plane_values("dolp", c.d, part_of(four));
    ASSERT_FALSE(v.ok()) << c.says;
    EXPECT_NE(v.message().find("plane dolp ("), std::string::npos) << v.message();
    EXPECT_NE(v.message().find(c.says), std::string::npos) << v.message();
  }
}

// A plane over the image cap is refused, so polarctl record writes nothing that polarctl
// demosaic refuses with its default --max-pixels.
TEST(RecordedFrame, PlanesOverTheImageCapAreRefused) {
  const std::uint32_t w = 8192, h = std::uint32_t(polar::kDefaultMaxImagePixels / 8192) + 2;
  const std::vector<std::uint8_t> big(std::size_t(w) * h, 7);
  auto over = raw_codes(header_with_bits(8), raw_descriptor(polar::v1::PLANE_DTYPE_U8, int(w), int(h), 1.0 / 255),
                        part_of(big));
  ASSERT_FALSE(over.ok());
  EXPECT_NE(over.message().find("more than the limit of " + std::to_string(polar::kDefaultMaxImagePixels)),
            std::string::npos)
      << over.message();
  const std::vector<std::uint8_t> at(polar::kDefaultMaxImagePixels, 7);
  EXPECT_TRUE(raw_codes(header_with_bits(8), raw_descriptor(polar::v1::PLANE_DTYPE_U8, 8192, 4096, 1.0 / 255),
                        part_of(at))
                  .ok());
}

class RecordedFrameFiles : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("polar-recorded-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

RawCodes codes_of(int w, int h) {
  RawCodes raw;
  raw.width = w;
  raw.height = h;
  raw.bits = 12;
  std::uint32_t x = 12345; // noise, so the PNG does not compress to nothing
  for (int i = 0; i < w * h; ++i) {
    x = x * 1664525u + 1013904223u;
    raw.codes.push_back(std::uint16_t(i < 16 ? i : (x >> 20)));
  }
  return raw;
}

TEST_F(RecordedFrameFiles, WritesMosaicAndMetaThatReadBack) {
  polar::v1::FrameHeader header = header_with_bits(12);
  header.mutable_mosaic_phase()->set_dx(1);
  ASSERT_TRUE(write_recorded_frame(dir_.string(), "frame000001", "PC-1/polar", header, codes_of(64, 32)).ok());
  const auto frame = dir_ / "frame000001";
  std::vector<std::string> names;
  for (const auto &e : std::filesystem::directory_iterator(frame))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"meta.json", "mosaic.png"}));
  // Read back with the header cap, as polarctl demosaic reads it.
  auto back = polar::read_mosaic_file((frame / "mosaic.png").string(), {.bits = 12});
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->width(), 64);
  EXPECT_FLOAT_EQ(back->at(5, 0), 5.0f / 4095.0f); // at(x, y)
  std::stringstream meta;
  meta << std::ifstream(frame / "meta.json").rdbuf();
  EXPECT_NE(meta.str().find("\"bits\": 12,\n  \"phase\": \"1,0\""), std::string::npos) << meta.str();
  EXPECT_EQ(meta.str().back(), '\n');
}

// A write that fails part-way (the file size limit stands in for a full disk) leaves neither
// file and no temporary one.
TEST_F(RecordedFrameFiles, AFailedWriteLeavesNoFrameFiles) {
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  rlimit small = old;
  small.rlim_cur = 2048;
  auto *previous = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const polar::Status s =
      write_recorded_frame(dir_.string(), "frame000001", "PC-1/polar", header_with_bits(12), codes_of(256, 256));
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("frame000001/mosaic.png"), std::string::npos) << s.message();
  EXPECT_TRUE(std::filesystem::is_empty(dir_ / "frame000001"));
}

} // namespace
} // namespace polarctl
