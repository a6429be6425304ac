#pragma once
// Camera bytes <-> sensor codes (the integers 0 .. 2^bits - 1 the sensor delivered), exact for
// every supported pixel format: what recordings store (recording/recording_file.h) and what a
// replaying camera sends back. decode_mosaic() gives the same pixels as code / (2^bits - 1).
#include <cstdint>
#include <span>
#include <vector>

#include "core/pixel_format.h"
#include "core/status.h"

namespace polar {

// Decodes `bytes` (at least image_bytes() long) into `codes` (resized to width*height). A value
// above 2^bits - 1 in a 16-bit container (a camera glitch) clamps to 2^bits - 1, as
// decode_mosaic() clamps it to 1. Width and height must be in 1..65536.
Status decode_codes(const PixelFormatInfo &format, std::span<const std::uint8_t> bytes, int width, int height,
                    std::vector<std::uint16_t> &codes);
// Encodes width*height codes into the format's bytes (resized to image_bytes()); unused bits of
// a packed format's last byte are zero. A code above 2^bits - 1 is an error naming the pixel.
Status encode_codes(const PixelFormatInfo &format, std::span<const std::uint16_t> codes, int width, int height,
                    std::vector<std::uint8_t> &bytes);

} // namespace polar
