// Inputs the fuzz targets found (docs/fuzzing.md), kept in fuzz/corpus/<target>/regression-*
// and read from there; the smoke runs of scripts/test.sh replay the same files.
#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
#include <string>
#include <vector>

#include "core/image_header.h"
#include "core/mosaic_io.h"

namespace polar {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A mosaic_file_fuzz input: its first byte picks the declared bits, the file follows.
Bytes mosaic_fuzz_file(const std::string &name) {
  std::ifstream in(std::string(POLAR_SOURCE_DIR) + "/fuzz/corpus/mosaic_file_fuzz/" + name, std::ios::binary);
  Bytes b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_GT(b.size(), 1u) << name << " is missing or empty";
  return b.size() > 1 ? Bytes(b.begin() + 1, b.end()) : Bytes{};
}

// A TIFF whose first IFD gives ImageWidth twice (4136, then 8) and ImageLength 512: the
// probe took the last width (8x512, under a 1 Mi pixel cap) while libtiff decodes with the
// first (4136x512 = 2.1 M pixels), so the cap was bypassed.
TEST(ImageHeaderRegression, TiffWithTwoImageWidthTagsIsRefusedBeforeDecoding) {
  const Bytes file = mosaic_fuzz_file("regression-tiff-two-widths");
  auto h = check_image_header(file, "two-widths.tiff", {.max_pixels = 1u << 20});
  ASSERT_FALSE(h.ok()) << "probe read " << h->width << "x" << h->height;
  EXPECT_NE(h.message().find("ImageWidth tag twice"), std::string::npos) << h.message();
  EXPECT_NE(h.message().find("two-widths.tiff"), std::string::npos) << h.message();

  MosaicFileOptions options;
  options.limits.max_pixels = 1u << 20;
  auto m = decode_mosaic(file, "two-widths.tiff", options);
  ASSERT_FALSE(m.ok()) << "decoded " << m->width() << "x" << m->height() << " past a cap of 1 Mi pixels";
  EXPECT_NE(m.message().find("tag twice"), std::string::npos) << m.message();
}

// An 8x8 8-bit TIFF declaring 27168x27168 tiles: OpenCV sizes its read buffer by the
// tile (4 bytes a pixel), so decoding it allocated 2.95 GB (found by the CI smoke run of
// mosaic_file_fuzz). The probe refuses tiles larger than the image rounded up to 16.
TEST(ImageHeaderRegression, TiffWithTilesLargerThanTheImageIsRefusedBeforeDecoding) {
  const Bytes file = mosaic_fuzz_file("regression-tiff-huge-tiles");
  auto h = check_image_header(file, "huge-tiles.tiff", {.max_pixels = 1u << 20});
  ASSERT_FALSE(h.ok()) << "probe read " << h->width << "x" << h->height;
  EXPECT_NE(h.message().find("its tiles are 27168x27168 for a 8x8 image"), std::string::npos) << h.message();
  EXPECT_NE(h.message().find("at most 16x16"), std::string::npos) << h.message();

  MosaicFileOptions options;
  options.limits.max_pixels = 1u << 20;
  auto m = decode_mosaic(file, "huge-tiles.tiff", options);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.message().find("tiles are 27168x27168"), std::string::npos) << m.message();
}

// Each of the four tags the probe reads, given twice in a hand-made IFD, is refused by name.
TEST(ImageHeaderRegression, AnyRepeatedSizeTagIsRefused) {
  const struct {
    std::uint16_t tag;
    const char *name;
  } tags[] = {{256, "ImageWidth"}, {257, "ImageLength"}, {258, "BitsPerSample"}, {277, "SamplesPerPixel"}};
  for (const auto &t : tags) {
    // Little-endian: header, IFD at 8 with 5 SHORT entries (width, height, the tag again...).
    Bytes b = {'I', 'I', 42, 0, 8, 0, 0, 0, 5, 0};
    auto entry = [&](std::uint16_t tag, std::uint16_t value) {
      for (std::uint8_t v : {std::uint8_t(tag), std::uint8_t(tag >> 8), std::uint8_t(3), std::uint8_t(0),
                             std::uint8_t(1), std::uint8_t(0), std::uint8_t(0), std::uint8_t(0),
                             std::uint8_t(value), std::uint8_t(value >> 8), std::uint8_t(0), std::uint8_t(0)})
        b.push_back(v);
    };
    entry(256, 8);
    entry(257, 8);
    entry(258, 16);
    entry(277, 1);
    entry(t.tag, 4);
    b.insert(b.end(), 4, 0);
    auto h = parse_image_header(b, "twice.tiff");
    ASSERT_FALSE(h.ok()) << t.name;
    EXPECT_NE(h.message().find(std::string(t.name) + " tag twice"), std::string::npos) << h.message();
  }
}

// Tiles up to the image rounded up to a multiple of 16 (TIFF's tile unit) are what tiled
// writers produce and pass; one more unit, or a tile size given only one way, is refused.
TEST(ImageHeaderRegression, TilesAreBoundedByTheImageRoundedUpTo16) {
  auto tiff = [](std::uint16_t tile_width, std::uint16_t tile_length, bool both) {
    const std::uint8_t entries = both ? 6 : 5;
    Bytes b = {'I', 'I', 42, 0, 8, 0, 0, 0, entries, 0};
    auto entry = [&](std::uint16_t tag, std::uint16_t value) {
      for (std::uint8_t v : {std::uint8_t(tag), std::uint8_t(tag >> 8), std::uint8_t(3), std::uint8_t(0),
                             std::uint8_t(1), std::uint8_t(0), std::uint8_t(0), std::uint8_t(0),
                             std::uint8_t(value), std::uint8_t(value >> 8), std::uint8_t(0), std::uint8_t(0)})
        b.push_back(v);
    };
    entry(256, 40);
    entry(257, 24);
    entry(258, 16);
    entry(277, 1);
    entry(322, tile_width);
    if (both)
      entry(323, tile_length);
    b.insert(b.end(), 4, 0);
    return b;
  };
  EXPECT_TRUE(parse_image_header(tiff(48, 32, true), "t.tiff").ok());
  EXPECT_TRUE(parse_image_header(tiff(16, 16, true), "t.tiff").ok());
  auto wide = parse_image_header(tiff(64, 32, true), "t.tiff");
  ASSERT_FALSE(wide.ok());
  EXPECT_NE(wide.message().find("tiles are 64x32 for a 40x24 image (a tile may be at most 48x32"), std::string::npos)
      << wide.message();
  EXPECT_FALSE(parse_image_header(tiff(48, 48, true), "t.tiff").ok());
  auto half = parse_image_header(tiff(16, 0, false), "t.tiff");
  ASSERT_FALSE(half.ok());
  EXPECT_NE(half.message().find("needs nonzero TileWidth and TileLength"), std::string::npos) << half.message();
}

} // namespace
} // namespace polar
