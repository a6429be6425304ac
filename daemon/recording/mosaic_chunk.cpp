#include "recording/mosaic_chunk.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

namespace polar::recording {

static_assert(std::endian::native == std::endian::little, "/mosaic chunks are little-endian uint16");

Status encode_mosaic_chunk(const Compression &compression, std::span<const std::uint16_t> codes,
                           std::uint16_t max_code, std::vector<std::uint8_t> &chunk) {
  if (compression.kind == Compression::Kind::None)
    return Status::error("compression none has no chunk to encode");
  if (const auto top = std::max_element(codes.begin(), codes.end()); top != codes.end() && *top > max_code)
    return Status::error("code " + std::to_string(*top) + " above " + std::to_string(max_code));
  const std::size_t bytes = codes.size() * 2;
  std::vector<std::uint8_t> shuffled;
  const std::uint8_t *input = reinterpret_cast<const std::uint8_t *>(codes.data());
  if (compression.kind == Compression::Kind::ShuffleDeflate) {
    // HDF5's shuffle filter for 2-byte elements: byte 0 of every element, then byte 1.
    shuffled.resize(bytes);
    const std::size_t n = codes.size();
    for (std::size_t i = 0; i < n; ++i) {
      shuffled[i] = std::uint8_t(codes[i]);
      shuffled[n + i] = std::uint8_t(codes[i] >> 8);
    }
    input = shuffled.data();
  }
  uLongf size = compressBound(uLong(bytes));
  chunk.resize(size);
  if (compress2(chunk.data(), &size, input, uLong(bytes), compression.level) != Z_OK)
    return Status::error("zlib could not compress a " + std::to_string(bytes) + "-byte frame");
  chunk.resize(size);
  return {};
}

} // namespace polar::recording
