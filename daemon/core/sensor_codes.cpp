#include "core/sensor_codes.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace polar {
namespace {

constexpr int kMaxSide = 65536;

Status check_size(const PixelFormatInfo &format, int width, int height) {
  if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide)
    return Status::error(std::string(format.name) + " frame size " + std::to_string(width) + "x" +
                         std::to_string(height) + " is invalid; width and height must be in 1.." +
                         std::to_string(kMaxSide));
  return {};
}

// Packed LSB-first layouts (Mono10p, Mono12p) are one bit stream: pixel i occupies bits
// [i*bits, (i+1)*bits). Four pixels are a whole number of bytes (5 or 6), read and written as
// one little-endian word, like core/pixel_format.cpp.
std::uint64_t load_le(const std::uint8_t *p, std::size_t bytes) {
  std::uint64_t w = 0;
  for (std::size_t k = bytes; k-- > 0;)
    w = w << 8 | p[k];
  return w;
}

void store_le(std::uint64_t w, std::uint8_t *p, std::size_t bytes) {
  for (std::size_t k = 0; k < bytes; ++k)
    p[k] = std::uint8_t(w >> (8 * k));
}

// The four codes of one group of a packed layout, from and to its word.
void unpack_group(PixelLayout layout, std::uint64_t w, std::uint16_t *o) {
  switch (layout) {
  case PixelLayout::Packed10Lsb:
    for (int k = 0; k < 4; ++k)
      o[k] = std::uint16_t(w >> (10 * k) & 0x3FF);
    break;
  case PixelLayout::Packed12Lsb:
    for (int k = 0; k < 4; ++k)
      o[k] = std::uint16_t(w >> (12 * k) & 0xFFF);
    break;
  case PixelLayout::Packed12GigE:
    // Each 3-byte half: p0[11:4], p1[3:0] << 4 | p0[3:0], p1[11:4].
    for (int h = 0; h < 2; ++h) {
      const std::uint32_t b = std::uint32_t(w >> (24 * h));
      o[2 * h] = std::uint16_t((b & 0xFF) << 4 | (b >> 8 & 0x0F));
      o[2 * h + 1] = std::uint16_t(b >> 12 & 0xFFF);
    }
    break;
  default: break;
  }
}

std::uint64_t pack_group(PixelLayout layout, const std::uint16_t *p) {
  std::uint64_t w = 0;
  switch (layout) {
  case PixelLayout::Packed10Lsb:
    for (int k = 0; k < 4; ++k)
      w |= std::uint64_t(p[k]) << (10 * k);
    break;
  case PixelLayout::Packed12Lsb:
    for (int k = 0; k < 4; ++k)
      w |= std::uint64_t(p[k]) << (12 * k);
    break;
  case PixelLayout::Packed12GigE:
    for (int h = 0; h < 2; ++h) {
      const std::uint32_t p0 = p[2 * h], p1 = p[2 * h + 1];
      const std::uint32_t half = (p0 >> 4) | ((p0 & 0x0F) | (p1 & 0x0F) << 4) << 8 | (p1 >> 4) << 16;
      w |= std::uint64_t(half) << (24 * h);
    }
    break;
  default: break;
  }
  return w;
}

constexpr std::size_t group_bytes(int bits) { return std::size_t(bits) / 2; } // 4 pixels: 5 or 6 bytes

} // namespace

Status decode_codes(const PixelFormatInfo &format, std::span<const std::uint8_t> bytes, int width, int height,
                    std::vector<std::uint16_t> &codes) {
  if (Status s = check_size(format, width, height); !s)
    return s;
  const std::size_t needed = image_bytes(format, width, height);
  if (bytes.size() < needed)
    return Status::error(std::string(format.name) + " frame of " + std::to_string(width) + "x" +
                         std::to_string(height) + " needs " + std::to_string(needed) + " bytes, got " +
                         std::to_string(bytes.size()));
  const std::size_t n = std::size_t(width) * std::size_t(height);
  codes.resize(n);
  const std::uint8_t *in = bytes.data();
  std::uint16_t *out = codes.data();
  const std::uint16_t max = std::uint16_t((std::uint32_t(1) << format.bits) - 1);
  switch (format.layout) {
  case PixelLayout::U8:
    for (std::size_t i = 0; i < n; ++i)
      out[i] = in[i];
    break;
  case PixelLayout::U16:
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint16_t v = std::uint16_t(in[2 * i] | in[2 * i + 1] << 8);
      out[i] = std::min(v, max);
    }
    break;
  case PixelLayout::Packed10Lsb:
  case PixelLayout::Packed12Lsb:
  case PixelLayout::Packed12GigE: {
    const std::size_t gb = group_bytes(format.bits);
    const std::size_t full = n / 4;
    for (std::size_t g = 0; g < full; ++g)
      unpack_group(format.layout, load_le(in + g * gb, gb), out + 4 * g);
    if (const std::size_t rest = n - 4 * full; rest != 0) {
      std::uint16_t last[4];
      unpack_group(format.layout, load_le(in + full * gb, needed - full * gb), last);
      std::copy_n(last, rest, out + 4 * full);
    }
    break;
  }
  }
  return {};
}

Status encode_codes(const PixelFormatInfo &format, std::span<const std::uint16_t> codes, int width, int height,
                    std::vector<std::uint8_t> &bytes) {
  if (Status s = check_size(format, width, height); !s)
    return s;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  if (codes.size() != n)
    return Status::error(std::string(format.name) + " frame of " + std::to_string(width) + "x" +
                         std::to_string(height) + " needs " + std::to_string(n) + " codes, got " +
                         std::to_string(codes.size()));
  const std::uint16_t max = std::uint16_t((std::uint32_t(1) << format.bits) - 1);
  const std::uint16_t *in = codes.data();
  if (const auto *bad = std::find_if(in, in + n, [max](std::uint16_t c) { return c > max; }); bad != in + n)
    return Status::error(std::string(format.name) + " code " + std::to_string(*bad) + " at pixel " +
                         std::to_string(bad - in) + " is above " + std::to_string(max) + " (the format's " +
                         std::to_string(format.bits) + " bits)");
  bytes.assign(image_bytes(format, width, height), 0);
  std::uint8_t *out = bytes.data();
  switch (format.layout) {
  case PixelLayout::U8:
    for (std::size_t i = 0; i < n; ++i)
      out[i] = std::uint8_t(in[i]);
    break;
  case PixelLayout::U16:
    for (std::size_t i = 0; i < n; ++i) {
      out[2 * i] = std::uint8_t(in[i]);
      out[2 * i + 1] = std::uint8_t(in[i] >> 8);
    }
    break;
  case PixelLayout::Packed10Lsb:
  case PixelLayout::Packed12Lsb:
  case PixelLayout::Packed12GigE: {
    const std::size_t gb = group_bytes(format.bits);
    const std::size_t full = n / 4;
    for (std::size_t g = 0; g < full; ++g)
      store_le(pack_group(format.layout, in + 4 * g), out + g * gb, gb);
    if (const std::size_t rest = n - 4 * full; rest != 0) {
      std::uint16_t last[4] = {};
      std::copy_n(in + 4 * full, rest, last);
      store_le(pack_group(format.layout, last), out + full * gb, bytes.size() - full * gb);
    }
    break;
  }
  }
  return {};
}

} // namespace polar
