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

} // namespace
} // namespace polar
