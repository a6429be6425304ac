// The header probe (core/image_header.h) on headers the tests write byte by byte — PNG and
// TIFF that declare huge sizes, truncated headers, wrong magic — and the staged output
// files (core/staged_files.h) on a write that fails.
#include "core/image_header.h"

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <sys/resource.h>
#include <unistd.h>

#include "core/mosaic_io.h"
#include "core/staged_files.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

void put_be32(Bytes &b, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8)
    b.push_back(std::uint8_t(v >> s));
}

std::uint32_t crc32(const std::uint8_t *p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k)
      c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}

// A PNG signature and a well-formed IHDR chunk (CRC included) declaring width x height;
// `tail` bytes of junk stand in for the IDAT a hostile file would carry.
Bytes png_header(std::uint32_t width, std::uint32_t height, std::uint8_t bit_depth = 16, std::uint8_t colour = 0,
                 std::size_t tail = 0) {
  Bytes b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  put_be32(b, 13);
  const std::size_t type_at = b.size();
  for (char c : std::string("IHDR"))
    b.push_back(std::uint8_t(c));
  put_be32(b, width);
  put_be32(b, height);
  for (std::uint8_t v : {bit_depth, colour, std::uint8_t(0), std::uint8_t(0), std::uint8_t(0)})
    b.push_back(v);
  put_be32(b, crc32(&b[type_at], b.size() - type_at));
  b.insert(b.end(), tail, 0x55);
  return b;
}

struct Entry {
  std::uint16_t tag, type;
  std::uint32_t count, value;
};

// A classic TIFF: 8-byte header, `gap` bytes, then the first IFD with `entries`.
Bytes tiff(bool little, const std::vector<Entry> &entries, std::uint32_t gap = 0) {
  Bytes b;
  auto u16 = [&](std::uint32_t v) {
    if (little)
      b.insert(b.end(), {std::uint8_t(v), std::uint8_t(v >> 8)});
    else
      b.insert(b.end(), {std::uint8_t(v >> 8), std::uint8_t(v)});
  };
  auto u32 = [&](std::uint32_t v) {
    if (little)
      b.insert(b.end(), {std::uint8_t(v), std::uint8_t(v >> 8), std::uint8_t(v >> 16), std::uint8_t(v >> 24)});
    else
      put_be32(b, v);
  };
  b.push_back(little ? 'I' : 'M');
  b.push_back(little ? 'I' : 'M');
  u16(42);
  u32(8 + gap);
  b.insert(b.end(), gap, 0);
  u16(std::uint32_t(entries.size()));
  for (const Entry &e : entries) {
    u16(e.tag);
    u16(e.type);
    u32(e.count);
    if (e.type == 3 && e.count == 1) { // a SHORT value sits in the first two bytes
      u16(e.value);
      u16(0);
    } else {
      u32(e.value);
    }
  }
  u32(0); // no next IFD
  return b;
}

class ImageHeader : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-image-header-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string &name, const Bytes &bytes) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()));
    return p;
  }
  fs::path dir_;
};

TEST_F(ImageHeader, PngDeclaringAHugeSizeIsReadFromIhdrAndRefusedOverTheCap) {
  auto h = parse_image_header(png_header(20000, 20000, 16, 0, 1000), "x.png");
  ASSERT_TRUE(h.ok()) << h.message();
  EXPECT_EQ(h->format, "PNG");
  EXPECT_EQ(h->width, 20000u);
  EXPECT_EQ(h->height, 20000u);
  EXPECT_EQ(h->channels, 1);
  EXPECT_EQ(h->bits_per_sample, 16);

  const std::string path = write("huge.png", png_header(20000, 20000, 16, 0, 1000));
  auto refused = check_image_file(path, {.max_pixels = 1000000, .raise_hint = "--max-pixels N raises it"});
  ASSERT_FALSE(refused.ok());
  for (const std::string &part : {path, std::string("20000x20000"), std::string("400000000 pixels"),
                                 std::string("limit of 1000000 pixels"), std::string("--max-pixels N raises it")})
    EXPECT_NE(refused.message().find(part), std::string::npos) << part << " in: " << refused.message();
  // At the cap it passes; the default cap refuses 20000x20000 (and the 8000x8000).
  EXPECT_TRUE(check_image_file(path, {.max_pixels = 400000000}).ok());
  EXPECT_FALSE(check_image_file(path).ok());
  EXPECT_FALSE(check_image_file(write("8k.png", png_header(8000, 8000)), {}).ok());
  EXPECT_TRUE(check_image_file(write("imx253.png", png_header(4096, 3000)), {}).ok());
  EXPECT_GE(kDefaultMaxImagePixels, 4096u * 3000u * 2u) << "room over the largest polarization sensor";
}

TEST_F(ImageHeader, PngColourTypesGiveChannels) {
  for (auto [colour, channels] : {std::pair{0, 1}, {2, 3}, {3, 3}, {4, 2}, {6, 4}}) {
    auto h = parse_image_header(png_header(4, 4, 8, std::uint8_t(colour)), "c.png");
    ASSERT_TRUE(h.ok()) << h.message();
    EXPECT_EQ(h->channels, channels) << "colour type " << colour;
  }
  auto bad = parse_image_header(png_header(4, 4, 8, 5), "c.png");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("colour type 5"), std::string::npos) << bad.message();
}

TEST_F(ImageHeader, TiffInBothByteOrdersShortAndLong) {
  for (bool little : {true, false}) {
    SCOPED_TRACE(little ? "II" : "MM");
    // LONG width, SHORT height, after a 1000-byte gap (libtiff writes the IFD after the data).
    auto h = parse_image_header(
        tiff(little, {{256, 4, 1, 100000}, {257, 3, 1, 50000}, {258, 3, 1, 32}, {277, 3, 1, 1}}, 1000), "t.tiff");
    ASSERT_TRUE(h.ok()) << h.message();
    EXPECT_EQ(h->format, "TIFF");
    EXPECT_EQ(h->width, 100000u);
    EXPECT_EQ(h->height, 50000u);
    EXPECT_EQ(h->bits_per_sample, 32);
    EXPECT_EQ(h->channels, 1);
    const std::string path = write(little ? "le.tiff" : "be.tiff",
                                   tiff(little, {{256, 4, 1, 100000}, {257, 3, 1, 50000}}, 1000));
    auto refused = check_image_file(path, {});
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.message().find("100000x50000"), std::string::npos) << refused.message();
  }
  // BitsPerSample of three samples is stored at an offset: its first value is read there.
  Bytes rgb = tiff(true, {{256, 3, 1, 8}, {257, 3, 1, 8}, {258, 3, 3, 0}, {277, 3, 1, 3}});
  const std::uint32_t at = std::uint32_t(rgb.size());
  rgb.insert(rgb.end(), {16, 0, 16, 0, 16, 0});
  rgb[8 + 2 + 2 * 12 + 8] = std::uint8_t(at); // the offset of entry 2's values
  auto h = parse_image_header(rgb, "rgb.tiff");
  ASSERT_TRUE(h.ok()) << h.message();
  EXPECT_EQ(h->channels, 3);
  EXPECT_EQ(h->bits_per_sample, 16);
}

TEST_F(ImageHeader, TruncatedHeadersAreRefused) {
  const Bytes png = png_header(64, 64);
  for (std::size_t n : {9u, 16u, 20u, 25u}) {
    auto r = parse_image_header({png.data(), n}, "short.png");
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_NE(r.message().find("truncated"), std::string::npos) << r.message();
  }
  const Bytes t = tiff(true, {{256, 4, 1, 64}, {257, 4, 1, 64}});
  for (std::size_t n : {std::size_t(3), std::size_t(7), std::size_t(9), std::size_t(20), t.size() - 5}) {
    auto r = parse_image_header({t.data(), n}, "short.tiff");
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_NE(r.message().find("truncated"), std::string::npos) << n << ": " << r.message();
  }
  // An IFD offset far beyond the end of the file.
  Bytes far = t;
  far[4] = 0xFF, far[5] = 0xFF, far[6] = 0xFF, far[7] = 0x7F;
  auto r = parse_image_header(far, "far.tiff");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("offset 2147483647"), std::string::npos) << r.message();
  // The same through a file: only what exists is read.
  auto f = probe_image_file(write("short.png", Bytes(png.begin(), png.begin() + 20)));
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.message().find("truncated"), std::string::npos) << f.message();
}

TEST_F(ImageHeader, WrongMagicBigTiffAndBadTiffsAreRefused) {
  const std::string gif = "GIF89a\x01\x00";
  auto r = parse_image_header({reinterpret_cast<const std::uint8_t *>(gif.data()), gif.size()}, "g.png");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("'g.png' is not an image"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("47 49 46 38"), std::string::npos) << r.message();
  auto empty = probe_image_file(write("empty.png", {}));
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.message().find("is empty"), std::string::npos) << empty.message();

  Bytes big = {'I', 'I', 43, 0, 8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  auto b = parse_image_header(big, "b.tiff");
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.message().find("BigTIFF"), std::string::npos) << b.message();

  auto no_height = parse_image_header(tiff(true, {{256, 4, 1, 64}}), "nh.tiff");
  ASSERT_FALSE(no_height.ok());
  EXPECT_NE(no_height.message().find("ImageLength"), std::string::npos) << no_height.message();
  auto zero = parse_image_header(png_header(0, 64), "z.png");
  ASSERT_FALSE(zero.ok());
  EXPECT_NE(zero.message().find("0x64"), std::string::npos) << zero.message();
  auto typed = parse_image_header(tiff(true, {{256, 5, 1, 64}, {257, 4, 1, 64}}), "r.tiff");
  ASSERT_FALSE(typed.ok());
  EXPECT_NE(typed.message().find("ImageWidth tag has type 5"), std::string::npos) << typed.message();

  auto dir = probe_image_file(dir_.string());
  ASSERT_FALSE(dir.ok());
  EXPECT_NE(dir.message().find("is a directory; accepted: a regular file"), std::string::npos) << dir.message();
  auto missing = probe_image_file((dir_ / "nope.png").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("No such file or directory"), std::string::npos) << missing.message();
}

TEST_F(ImageHeader, AgreesWithOpenCvOnFilesItWrites) {
  const std::string png8 = (dir_ / "a.png").string(), png16 = (dir_ / "b.png").string();
  const std::string tif16 = (dir_ / "c.tiff").string(), tif32 = (dir_ / "d.tiff").string();
  ASSERT_TRUE(cv::imwrite(png8, cv::Mat(6, 10, CV_8UC1, cv::Scalar(3))));
  ASSERT_TRUE(cv::imwrite(png16, cv::Mat(8, 12, CV_16UC1, cv::Scalar(3))));
  ASSERT_TRUE(cv::imwrite(tif16, cv::Mat(300, 2, CV_16UC1, cv::Scalar(3))));
  ASSERT_TRUE(cv::imwrite(tif32, cv::Mat(4, 70000, CV_32FC1, cv::Scalar(0.5))));
  struct Case {
    std::string path, format;
    std::uint64_t w, h;
    int bits;
  } cases[] = {{png8, "PNG", 10, 6, 8}, {png16, "PNG", 12, 8, 16}, {tif16, "TIFF", 2, 300, 16}, {tif32, "TIFF", 70000, 4, 32}};
  for (const auto &c : cases) {
    auto h = probe_image_file(c.path);
    ASSERT_TRUE(h.ok()) << h.message();
    EXPECT_EQ(h->format, c.format) << c.path;
    EXPECT_EQ(h->width, c.w) << c.path;
    EXPECT_EQ(h->height, c.h) << c.path;
    EXPECT_EQ(h->channels, 1) << c.path;
    EXPECT_EQ(h->bits_per_sample, c.bits) << c.path;
  }
}

TEST_F(ImageHeader, ReadersRefuseOverTheCapBeforeDecoding) {
  // 20000x20000 16-bit: decoding would take 800 MB; refused from the header at once.
  const std::string huge = write("huge.png", png_header(20000, 20000, 16, 0, 100000));
  const auto start = std::chrono::steady_clock::now();
  auto m = read_mosaic_file(huge);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.message().find("limit of " + std::to_string(kDefaultMaxImagePixels)), std::string::npos)
      << m.message();
  auto t = read_float_tiff(write("huge.tiff", tiff(false, {{256, 4, 1, 30000}, {257, 4, 1, 30000}})));
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.message().find("30000x30000"), std::string::npos) << t.message();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));

  // A real file: the cap is inclusive, one pixel less refuses it.
  const std::string real = (dir_ / "real.png").string();
  ASSERT_TRUE(cv::imwrite(real, cv::Mat(4, 6, CV_8UC1, cv::Scalar(10))));
  EXPECT_TRUE(read_mosaic_file(real, {.limits = {.max_pixels = 24}}).ok());
  auto under = read_mosaic_file(real, {.limits = {.max_pixels = 23, .raise_hint = "raise it"}});
  ASSERT_FALSE(under.ok());
  EXPECT_NE(under.message().find("6x4 image (24 pixels), more than the limit of 23 pixels; raise it"),
            std::string::npos)
      << under.message();
  // A colour image is refused from its header too.
  auto colour = read_mosaic_file(write("rgb.png", png_header(20000, 2, 8, 2)));
  ASSERT_FALSE(colour.ok());
  EXPECT_NE(colour.message().find("3 channels"), std::string::npos) << colour.message();
}

class StagedFilesTest : public ImageHeader {};

std::vector<std::string> names_in(const fs::path &dir) {
  std::vector<std::string> out;
  for (const auto &e : fs::directory_iterator(dir))
    out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST_F(StagedFilesTest, FilesAppearOnlyOnCommit) {
  const Bytes data(1000, 7);
  {
    StagedFiles files(dir_.string());
    ASSERT_TRUE(files.add("a.tiff", data).ok());
    ASSERT_TRUE(files.add("b.png", data).ok());
    const auto staged = names_in(dir_);
    ASSERT_EQ(staged.size(), 2u);
    for (const auto &n : staged) {
      EXPECT_EQ(n.front(), '.') << n;
      EXPECT_TRUE(n.ends_with(".tmp")) << n;
    }
    ASSERT_TRUE(files.commit().ok());
  }
  EXPECT_EQ(names_in(dir_), (std::vector<std::string>{"a.tiff", "b.png"}));
  EXPECT_EQ(fs::file_size(dir_ / "a.tiff"), 1000u);
  {
    StagedFiles abandoned(dir_.string());
    ASSERT_TRUE(abandoned.add("c.tiff", data).ok());
  } // not committed: its temporary file is removed
  EXPECT_EQ(names_in(dir_), (std::vector<std::string>{"a.tiff", "b.png"}));
}

// A write that fails part-way (the file size limit stands in for a full disk; the
// integration test uses a real full tmpfs where it may mount one).
TEST_F(StagedFilesTest, AFailedWriteLeavesNoFile) {
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto *previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  Status s;
  {
    StagedFiles files(dir_.string());
    ASSERT_TRUE(files.add("small.tiff", Bytes(100, 1)).ok());
    s = files.add("big.tiff", Bytes(100000, 1));
  }
  Status single = write_float_tiff((dir_ / "plane.tiff").string(), ImageF(200, 200, 0.5f));
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("big.tiff"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("too large"), std::string::npos) << s.message(); // strerror(EFBIG)
  ASSERT_FALSE(single.ok());
  EXPECT_NE(single.message().find("plane.tiff"), std::string::npos) << single.message();
  EXPECT_TRUE(names_in(dir_).empty()) << names_in(dir_).front();
}

} // namespace
} // namespace polar
