#pragma once
// One frame's /mosaic chunk as HDF5's filters of `compression` store it (shuffle: the low
// bytes of every code, then the high bytes; deflate: zlib's compress2 at the level), so that
// frames can be compressed on several threads and written with H5Dwrite_chunk
// (RecordingWriter::append_chunk): the file is the one the filter pipeline would have written,
// and any HDF5 reader decompresses it.
#include <cstdint>
#include <span>
#include <vector>

#include "core/status.h"
#include "recording/recording_file.h"

namespace polar::recording {

// `codes` must all be <= max_code (the error names the first above); `chunk` is resized.
// Compression::Kind::None is refused (there is nothing to encode: use append()).
Status encode_mosaic_chunk(const Compression &compression, std::span<const std::uint16_t> codes,
                           std::uint16_t max_code, std::vector<std::uint8_t> &chunk);

} // namespace polar::recording
