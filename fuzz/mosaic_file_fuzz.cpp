// Mosaic image files: arbitrary bytes through decode_mosaic() (core/mosaic_io.h), what
// polarctl demosaic and recorded frames run on a file: the PNG/TIFF header probe with the
// pixel cap, OpenCV's decode, then the mosaic checks (one channel, even size, depth, values
// within the declared bits). The cap here is 1 Mi pixels instead of 32 Mi so that a run
// spends its time on parsing, not on decoding big images; the code path is the same.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include <opencv2/core/utils/logger.hpp>

#include "core/mosaic_io.h"

namespace {

void require(bool condition) {
  if (!condition)
    std::abort();
}

constexpr std::uint64_t kMaxPixels = std::uint64_t(1) << 20;

} // namespace

// OpenCV logs a warning for each odd TIFF it is given; at thousands a second that drowns
// the fuzzer's own output. Errors still show.
extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  // The header probe alone, as check_image_file runs it before any decode.
  auto header = polar::check_image_header(bytes, "fuzz.png", {.max_pixels = kMaxPixels});
  if (header.ok())
    require(header->width > 0 && header->height > 0 && header->pixels() <= kMaxPixels);
  // The first byte picks the declared bits (0 = the container's, else 1..16 or a bad value),
  // so the value checks see every depth; the rest of the input is the file.
  if (size == 0)
    return 0;
  polar::MosaicFileOptions options;
  options.bits = data[0] % 19 - 1; // -1 .. 17: both refusals of a bad value included
  options.limits.max_pixels = kMaxPixels;
  auto mosaic = polar::decode_mosaic(bytes.subspan(1), "fuzz.png", options);
  if (!mosaic.ok()) {
    require(!mosaic.message().empty());
    return 0;
  }
  require(mosaic->width() >= 2 && mosaic->height() >= 2 && mosaic->width() % 2 == 0 && mosaic->height() % 2 == 0);
  require(std::uint64_t(mosaic->width()) * std::uint64_t(mosaic->height()) <= kMaxPixels);
  return 0;
}
