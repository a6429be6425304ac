#pragma once
// Camera pixel formats, identified by the symbolic GenICam name Aravis reports (custom
// PFNC codes collide between vendors, names do not), and their decoding into a
// normalised float mosaic: every value in [0,1] of the format's full scale.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"
#include "core/status.h"

namespace polar {

enum class PixelLayout {
  U8,           // one byte per pixel
  U16,          // little-endian 16-bit container, value in the low `bits` bits
  Packed10Lsb,  // PFNC Mono10p: 4 pixels in 5 bytes, bit stream LSB first
  Packed12Lsb,  // PFNC Mono12p: 2 pixels in 3 bytes, bit stream LSB first
  Packed12GigE, // GigE Vision Mono12Packed: byte0 = p0[11:4], byte1 = p1[3:0]<<4 | p0[3:0], byte2 = p1[11:4]
};

struct PixelFormatInfo {
  std::string_view name; // GenICam symbolic name, e.g. "Mono12p", "PolarizeMono12p"
  PixelLayout layout;
  int bits;       // significant bits per pixel
  bool polarized; // a vendor's polarized code (same layout as its Mono counterpart)
};

// All formats we decode, in a stable order (used in error messages and docs).
std::span<const PixelFormatInfo> supported_pixel_formats();
// Their names, comma separated (for --help texts and error messages).
std::string supported_pixel_format_names();
// Looks a format up by its GenICam name; the error names the format and lists the accepted ones.
Result<const PixelFormatInfo *> find_pixel_format(std::string_view name);

// Bytes of a width x height image. Packed formats are one continuous bit stream over the
// whole image (rows are not padded), rounded up to whole bytes.
std::size_t image_bytes(const PixelFormatInfo &format, int width, int height);

// Decodes `data` (at least image_bytes() long; an error otherwise) into `out` (resized) as
// value / (2^bits - 1). Values above that range in a 16-bit container clamp to 1. Width and
// height must be in 1..65536.
Status decode_mosaic(const PixelFormatInfo &format, std::span<const std::uint8_t> data, int width, int height,
                     ImageF &out);
// Encodes normalised values (clamped to [0,1], rounded to nearest) into the format.
void encode_mosaic(const PixelFormatInfo &format, const ImageF &in, std::vector<std::uint8_t> &out);

} // namespace polar
