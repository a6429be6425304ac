#pragma once
// What an image file declares about itself, read from its header without decoding a pixel:
// PNG (the IHDR chunk) and classic TIFF (the first IFD, either byte order). Readers of
// image files from outside (polarctl demosaic, recorded frames, ground truth) check the
// declared size against a pixel cap with this before handing the file to a decoder, so a
// small file that declares a huge image is refused before it costs memory or time.
// A TIFF's tiles are checked too (at most the image rounded up to 16 each way): decoders
// size their buffers by the tile.
#include <cstdint>
#include <span>
#include <string>

#include "core/status.h"

namespace polar {

// Default cap on the pixels of an image file read by polard's tools: 32 Mi pixels
// (33,554,432, e.g. 8192x4096). The largest polarization sensors are the IMX250MZR
// (2448x2048, 5.0 Mpx) and the IMX253MZR (4096x3000, 12.3 Mpx); decoding and demosaicing
// an image at the cap takes about 1.3 GB.
inline constexpr std::uint64_t kDefaultMaxImagePixels = std::uint64_t(1) << 25;

struct ImageHeader {
  std::string format; // "PNG" or "TIFF"
  std::uint64_t width = 0, height = 0;
  int channels = 0;        // samples per pixel (PNG: from the colour type)
  int bits_per_sample = 0; // PNG bit depth / TIFF BitsPerSample (first value)
  std::uint64_t pixels() const { return width * height; }
};

// Parses the header of a PNG or classic TIFF held in `bytes` (the whole file, or at least
// its first bytes and, for TIFF, the first IFD). `origin` (e.g. the path) prefixes errors.
// Refused: unknown magic (only PNG and TIFF are accepted), BigTIFF, a truncated header, an
// IFD outside the bytes, a missing or zero width/height.
Result<ImageHeader> parse_image_header(std::span<const std::uint8_t> bytes, const std::string &origin);

// Reads only what parse_image_header needs from the file at `path` (a regular file).
Result<ImageHeader> probe_image_file(const std::string &path);

struct ImageLimits {
  std::uint64_t max_pixels = kDefaultMaxImagePixels;
  // Appended to the refusal when not empty: how the user raises the cap
  // (polarctl demosaic: "--max-pixels N raises it").
  std::string raise_hint{};
};

// probe_image_file, then refuses a declared size above `limits.max_pixels`. The error
// names the file, the declared size and the cap (and the raise hint).
Result<ImageHeader> check_image_file(const std::string &path, const ImageLimits &limits = {});

// The same on a file already open (core/input_file.h), for a reader that decodes the very
// file it checked (through /proc/self/fd/N, core/mosaic_io.cpp).
Result<ImageHeader> check_image_fd(int fd, const std::string &origin, const ImageLimits &limits);

// The same on a file's bytes held in memory (core/mosaic_io.h decode_mosaic; the fuzz target).
Result<ImageHeader> check_image_header(std::span<const std::uint8_t> bytes, const std::string &origin,
                                       const ImageLimits &limits);

} // namespace polar
