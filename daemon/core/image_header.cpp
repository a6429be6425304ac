#include "core/image_header.h"

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <functional>
#include <unistd.h>
#include <vector>

#include "core/input_file.h"

namespace polar {
namespace {

// Reads `n` bytes at `offset` into `out`; false if the source ends before.
using ReadAt = std::function<bool(std::uint64_t offset, std::size_t n, std::uint8_t *out)>;

std::string hex_prefix(const std::uint8_t *b, std::size_t n) {
  std::string s;
  char x[4];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(x, sizeof x, i ? " %02x" : "%02x", b[i]);
    s += x;
  }
  return s;
}

Status bad(const std::string &origin, const std::string &what) { return Status::error("'" + origin + "' " + what); }

std::uint32_t be32(const std::uint8_t *p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

Result<ImageHeader> parse_png(const ReadAt &read, const std::string &origin) {
  // Signature (8), then the IHDR chunk, which must come first: length 13, "IHDR", width,
  // height (big-endian), bit depth, colour type, ... (PNG spec, 11.2.2).
  std::array<std::uint8_t, 26> b{};
  if (!read(0, b.size(), b.data()))
    return bad(origin, "is a truncated PNG file: it ends inside its IHDR header");
  if (be32(&b[8]) != 13 || std::memcmp(&b[12], "IHDR", 4) != 0)
    return bad(origin, "is not a valid PNG file: its first chunk is not a 13-byte IHDR");
  ImageHeader h;
  h.format = "PNG";
  h.width = be32(&b[16]);
  h.height = be32(&b[20]);
  h.bits_per_sample = b[24];
  switch (b[25]) {
  case 0: h.channels = 1; break; // grayscale
  case 2: h.channels = 3; break; // RGB
  case 3: h.channels = 3; break; // palette (decoded to colour)
  case 4: h.channels = 2; break; // grayscale + alpha
  case 6: h.channels = 4; break; // RGBA
  default: return bad(origin, "is not a valid PNG file: colour type " + std::to_string(b[25]) + " is undefined");
  }
  if (h.width == 0 || h.height == 0 || h.width > 0x7FFFFFFFu || h.height > 0x7FFFFFFFu)
    return bad(origin, "is not a valid PNG file: it declares " + std::to_string(h.width) + "x" +
                           std::to_string(h.height) + " (PNG allows 1..2147483647 each way)");
  return h;
}

Result<ImageHeader> parse_tiff(const ReadAt &read, const std::string &origin, bool little) {
  auto u16 = [little](const std::uint8_t *p) -> std::uint32_t { return little ? p[0] | p[1] << 8 : p[0] << 8 | p[1]; };
  auto u32 = [little](const std::uint8_t *p) -> std::uint32_t {
    return little ? std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24
                  : be32(p);
  };
  std::array<std::uint8_t, 8> head{};
  if (!read(0, head.size(), head.data()))
    return bad(origin, "is a truncated TIFF file: it ends inside its 8-byte header");
  const std::uint32_t version = u16(&head[2]);
  if (version == 43)
    return bad(origin, "is a BigTIFF file, which is not supported (a classic TIFF or a PNG is expected)");
  if (version != 42)
    return bad(origin, "is not a valid TIFF file: version " + std::to_string(version) + " (42 expected)");
  const std::uint32_t ifd = u32(&head[4]);
  std::array<std::uint8_t, 2> count_bytes{};
  if (ifd < 8 || !read(ifd, 2, count_bytes.data()))
    return bad(origin, "is a truncated or invalid TIFF file: its first IFD at offset " + std::to_string(ifd) +
                           " is not inside the file");
  const std::uint32_t count = u16(count_bytes.data());
  std::vector<std::uint8_t> entries(std::size_t(count) * 12);
  if (count == 0 || !read(std::uint64_t(ifd) + 2, entries.size(), entries.data()))
    return bad(origin, "is a truncated or invalid TIFF file: its first IFD (offset " + std::to_string(ifd) + ", " +
                           std::to_string(count) + " entries) does not fit in the file");
  ImageHeader h;
  h.format = "TIFF";
  h.channels = 1;        // SamplesPerPixel's default
  h.bits_per_sample = 1; // BitsPerSample's default
  struct SizeTag {
    std::uint32_t tag;
    const char *name;
    bool seen = false;
    std::uint32_t value = 0;
  };
  std::array<SizeTag, 6> tags = {{{256, "ImageWidth"},
                                  {257, "ImageLength"},
                                  {258, "BitsPerSample"},
                                  {277, "SamplesPerPixel"},
                                  {322, "TileWidth"},
                                  {323, "TileLength"}}};
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint8_t *e = &entries[std::size_t(i) * 12];
    const std::uint32_t tag = u16(e), type = u16(e + 2), n = u32(e + 4);
    SizeTag *t = nullptr;
    for (SizeTag &candidate : tags)
      if (candidate.tag == tag)
        t = &candidate;
    if (!t)
      continue;
    const char *name = t->name;
    // A tag given twice would let this probe and the decoder read different sizes (libtiff
    // keeps the first ImageWidth, this loop the last: a file declaring 8 wide here decoded
    // 4136 wide, past the pixel cap; fuzz/corpus/mosaic_file_fuzz/regression-tiff-two-widths).
    bool &seen = t->seen;
    if (seen)
      return bad(origin, std::string("is not a valid TIFF file: its first IFD has the ") + name + " tag twice");
    seen = true;
    // The first value: SHORT (3) or LONG (4). It is inline when all values fit in 4 bytes,
    // else at the offset the entry holds (BitsPerSample of a multi-sample image).
    const std::size_t size = type == 3 ? 2 : type == 4 ? 4 : 0;
    if (size == 0 || n == 0)
      return bad(origin, std::string("is not a valid TIFF file: its ") + name + " tag has type " +
                             std::to_string(type) + " and " + std::to_string(n) + " values (SHORT or LONG expected)");
    std::uint8_t value[4] = {};
    if (std::uint64_t(size) * n <= 4)
      std::memcpy(value, e + 8, size);
    else if (!read(u32(e + 8), size, value))
      return bad(origin, std::string("is a truncated TIFF file: the value of its ") + name + " tag lies outside it");
    t->value = size == 2 ? u16(value) : u32(value);
  }
  const SizeTag &width = tags[0], &height = tags[1], &bits = tags[2], &samples = tags[3], &tile_width = tags[4],
                &tile_length = tags[5];
  if (!width.seen || !height.seen || width.value == 0 || height.value == 0)
    return bad(origin, "is not a valid TIFF file: its first IFD declares no nonzero ImageWidth and ImageLength");
  h.width = width.value;
  h.height = height.value;
  if (bits.seen)
    h.bits_per_sample = int(bits.value);
  if (samples.seen)
    h.channels = int(samples.value);
  // Decoders size their buffers by the tile, not the image: OpenCV reads each tile into a
  // 4-byte-per-pixel buffer, so an 8x8 image declaring 27168x27168 tiles took 2.95 GB
  // (fuzz/corpus/mosaic_file_fuzz/regression-tiff-huge-tiles). TIFF tiles are multiples of
  // 16, so a tile larger than the image rounded up to 16 only serves such an allocation.
  if (tile_width.seen || tile_length.seen) {
    const auto round16 = [](std::uint64_t v) { return (v + 15) / 16 * 16; };
    if (!tile_width.seen || !tile_length.seen || tile_width.value == 0 || tile_length.value == 0)
      return bad(origin, "is not a valid TIFF file: a tiled image needs nonzero TileWidth and TileLength");
    if (tile_width.value > round16(h.width) || tile_length.value > round16(h.height))
      return bad(origin, "is not a TIFF file polard reads: its tiles are " + std::to_string(tile_width.value) + "x" +
                             std::to_string(tile_length.value) + " for a " + std::to_string(h.width) + "x" +
                             std::to_string(h.height) + " image (a tile may be at most " +
                             std::to_string(round16(h.width)) + "x" + std::to_string(round16(h.height)) +
                             ", the image rounded up to a multiple of 16)");
  }
  return h;
}

Result<ImageHeader> parse(const ReadAt &read, const std::string &origin) {
  std::array<std::uint8_t, 8> magic{};
  std::size_t have = 0;
  while (have < magic.size() && read(have, 1, &magic[have]))
    ++have;
  static constexpr std::uint8_t png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (have == 8 && std::memcmp(magic.data(), png, 8) == 0)
    return parse_png(read, origin);
  if (have >= 2 && magic[0] == 'I' && magic[1] == 'I')
    return parse_tiff(read, origin, true);
  if (have >= 2 && magic[0] == 'M' && magic[1] == 'M')
    return parse_tiff(read, origin, false);
  return bad(origin, "is not an image polard reads: PNG or TIFF is expected, and it " +
                         (have ? "starts with bytes " + hex_prefix(magic.data(), have) : std::string("is empty")));
}

} // namespace

Result<ImageHeader> parse_image_header(std::span<const std::uint8_t> bytes, const std::string &origin) {
  return parse(
      [bytes](std::uint64_t offset, std::size_t n, std::uint8_t *out) {
        if (offset > bytes.size() || n > bytes.size() - offset)
          return false;
        std::memcpy(out, bytes.data() + offset, n);
        return true;
      },
      origin);
}

Result<ImageHeader> probe_image_fd(int fd, const std::string &origin) {
  return parse(
      [fd](std::uint64_t offset, std::size_t n, std::uint8_t *out) {
        std::size_t done = 0;
        while (done < n) {
          const ssize_t got = ::pread(fd, out + done, n - done, off_t(offset + done));
          if (got < 0 && errno == EINTR)
            continue;
          if (got <= 0)
            return false;
          done += std::size_t(got);
        }
        return true;
      },
      origin);
}

namespace {

Result<ImageHeader> apply_limits(Result<ImageHeader> h, const std::string &origin, const ImageLimits &limits) {
  if (h.ok() && h->pixels() > limits.max_pixels)
    return Status::error("'" + origin + "' declares a " + std::to_string(h->width) + "x" + std::to_string(h->height) +
                         " image (" + std::to_string(h->pixels()) + " pixels), more than the limit of " +
                         std::to_string(limits.max_pixels) + " pixels" +
                         (limits.raise_hint.empty() ? "" : "; " + limits.raise_hint));
  return h;
}

} // namespace

Result<ImageHeader> check_image_fd(int fd, const std::string &origin, const ImageLimits &limits) {
  return apply_limits(probe_image_fd(fd, origin), origin, limits);
}

Result<ImageHeader> check_image_header(std::span<const std::uint8_t> bytes, const std::string &origin,
                                       const ImageLimits &limits) {
  return apply_limits(parse_image_header(bytes, origin), origin, limits);
}

Result<ImageHeader> probe_image_file(const std::string &path) {
  return check_image_file(path, {.max_pixels = UINT64_MAX});
}

Result<ImageHeader> check_image_file(const std::string &path, const ImageLimits &limits) {
  auto file = InputFile::open(path, "image");
  if (!file.ok())
    return file.status();
  return check_image_fd(file->fd(), path, limits);
}

} // namespace polar
