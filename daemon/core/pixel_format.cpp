#include "core/pixel_format.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

namespace polar {
namespace {

// Vendors' polarized codes carry the same bytes as their Mono counterparts; only the
// name differs (LUCID "Polarize...", The Imaging Source "Polarized...", FLIR "Polarized...").
constexpr PixelFormatInfo kFormats[] = {
    {"Mono8", PixelLayout::U8, 8, false},
    {"Mono10", PixelLayout::U16, 10, false},
    {"Mono12", PixelLayout::U16, 12, false},
    {"Mono16", PixelLayout::U16, 16, false},
    {"Mono10p", PixelLayout::Packed10Lsb, 10, false},
    {"Mono12p", PixelLayout::Packed12Lsb, 12, false},
    {"Mono12Packed", PixelLayout::Packed12GigE, 12, false},
    // LUCID Vision Labs
    {"PolarizeMono8", PixelLayout::U8, 8, true},
    {"PolarizeMono12", PixelLayout::U16, 12, true},
    {"PolarizeMono12p", PixelLayout::Packed12Lsb, 12, true},
    {"PolarizeMono12Packed", PixelLayout::Packed12GigE, 12, true},
    {"PolarizeMono16", PixelLayout::U16, 16, true},
    // The Imaging Source
    {"PolarizedMono8", PixelLayout::U8, 8, true},
    {"PolarizedMono12Packed", PixelLayout::Packed12GigE, 12, true},
    {"PolarizedMono16", PixelLayout::U16, 16, true},
    // FLIR (Teledyne)
    {"Polarized8", PixelLayout::U8, 8, true},
    {"Polarized12p", PixelLayout::Packed12Lsb, 12, true},
    {"Polarized16", PixelLayout::U16, 16, true},
};

constexpr int kMaxSide = 65536;

std::uint32_t max_code(int bits) { return (std::uint32_t(1) << bits) - 1; }

// Round half up of the exact product: in double, x * max and + 0.5 are exact for a float x
// (24-bit mantissa times at most 16 bits). Clamping after the scaling, in this form, keeps
// the loop branch-free so it vectorises; NaN fails `> 0` and becomes 0.
inline std::uint32_t quantise(float x, double max) {
  double v = double(x) * max + 0.5;
  v = v > 0.0 ? v : 0.0;
  v = v < max + 0.25 ? v : max + 0.25; // truncates to max
  return std::uint32_t(std::int32_t(v));
}

inline std::uint64_t load_le64(const std::uint8_t *p) {
  std::uint64_t w;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(&w, p, 8);
  } else {
    w = 0;
    for (int k = 7; k >= 0; --k)
      w = w << 8 | p[k];
  }
  return w;
}

inline void store_le(std::uint64_t w, std::uint8_t *p, std::size_t bytes) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(p, &w, bytes);
  } else {
    for (std::size_t k = 0; k < bytes; ++k)
      p[k] = std::uint8_t(w >> (8 * k));
  }
}

// ---- decoding -----------------------------------------------------------------------

// One multiply per pixel vectorises; a 256-entry LUT would need gathers (measured ~3x slower).
void decode_u8(const std::uint8_t *__restrict in, std::size_t n, float *__restrict out) {
  const float inv = 1.f / 255.f;
  for (std::size_t i = 0; i < n; ++i)
    out[i] = float(in[i]) * inv;
}

void decode_u16(const std::uint8_t *__restrict in, std::size_t n, int bits, float *__restrict out) {
  const float inv = 1.f / float(max_code(bits)); // max * inv == 1 exactly for 8..16 bits
  if constexpr (std::endian::native == std::endian::little) {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint16_t v;
      std::memcpy(&v, in + 2 * i, 2);
      // A value above the format's range is a camera glitch; clamp it to full scale.
      out[i] = std::min(float(v) * inv, 1.f);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t v = std::uint32_t(in[2 * i]) | std::uint32_t(in[2 * i + 1]) << 8;
      out[i] = std::min(float(v) * inv, 1.f);
    }
  }
}

// Packed layouts are handled four pixels at a time: the group's bytes (5 or 6) are read
// as one little-endian 64-bit word, so each pixel is a shift and a mask, no byte juggling.
struct Packed10Lsb {
  static constexpr int kBytes = 5;
  static void decode(std::uint64_t w, float inv, float *o) {
    for (int k = 0; k < 4; ++k)
      o[k] = float(std::uint32_t(w >> (10 * k)) & 0x3FF) * inv;
  }
  static std::uint64_t encode(const std::uint32_t *p) {
    return std::uint64_t(p[0]) | std::uint64_t(p[1]) << 10 | std::uint64_t(p[2]) << 20 | std::uint64_t(p[3]) << 30;
  }
};

struct Packed12Lsb {
  static constexpr int kBytes = 6;
  static void decode(std::uint64_t w, float inv, float *o) {
    for (int k = 0; k < 4; ++k)
      o[k] = float(std::uint32_t(w >> (12 * k)) & 0xFFF) * inv;
  }
  static std::uint64_t encode(const std::uint32_t *p) {
    return std::uint64_t(p[0]) | std::uint64_t(p[1]) << 12 | std::uint64_t(p[2]) << 24 | std::uint64_t(p[3]) << 36;
  }
};

// Each 3-byte half: high 8 bits of p0, the two low nibbles (p1's on top), high 8 bits of p1.
struct Packed12GigE {
  static constexpr int kBytes = 6;
  static void decode(std::uint64_t w, float inv, float *o) {
    for (int h = 0; h < 2; ++h) {
      const std::uint32_t bits = std::uint32_t(w >> (24 * h));
      o[2 * h] = float((bits & 0xFF) << 4 | (bits >> 8 & 0x0F)) * inv;
      // p1's high byte sits right above its low nibble: one shift and mask.
      o[2 * h + 1] = float(bits >> 12 & 0xFFF) * inv;
    }
  }
  static std::uint64_t encode(const std::uint32_t *p) {
    std::uint64_t w = 0;
    for (int h = 0; h < 2; ++h) {
      const std::uint32_t p0 = p[2 * h], p1 = p[2 * h + 1];
      const std::uint32_t half = (p0 >> 4) | ((p0 & 0x0F) | (p1 & 0x0F) << 4) << 8 | (p1 >> 4) << 16;
      w |= std::uint64_t(half) << (24 * h);
    }
    return w;
  }
};

template <typename Group>
void decode_packed(const std::uint8_t *__restrict in, std::size_t n, int bits, float *__restrict out) {
  const float inv = 1.f / float(max_code(bits));
  const std::size_t bytes = (n * std::size_t(bits) + 7) / 8;
  const std::size_t groups = (n + 3) / 4;
  // Fast path: groups whose 8-byte word lies inside the buffer and whose 4 pixels all exist.
  const std::size_t fast = std::min(n / 4, bytes >= 8 ? (bytes - 8) / Group::kBytes + 1 : 0);
  for (std::size_t g = 0; g < fast; ++g)
    Group::decode(load_le64(in + g * Group::kBytes), inv, out + 4 * g);

  // The last one or two groups: copy what exists into a zero-padded word.
  for (std::size_t g = fast; g < groups; ++g) {
    std::uint8_t padded[8] = {};
    std::memcpy(padded, in + g * Group::kBytes, std::min<std::size_t>(Group::kBytes, bytes - g * Group::kBytes));
    float decoded[4];
    Group::decode(load_le64(padded), inv, decoded);
    std::copy_n(decoded, std::min<std::size_t>(4, n - 4 * g), out + 4 * g);
  }
}

// ---- encoding -----------------------------------------------------------------------

template <typename Group>
void encode_packed(const float *in, std::size_t n, int bits, std::uint8_t *out) {
  const double max = max_code(bits);
  const std::size_t bytes = (n * std::size_t(bits) + 7) / 8;
  const std::size_t full = n / 4;
  std::uint32_t codes[4];
  for (std::size_t g = 0; g < full; ++g) {
    for (int k = 0; k < 4; ++k)
      codes[k] = quantise(in[4 * g + k], max);
    store_le(Group::encode(codes), out + g * Group::kBytes, Group::kBytes);
  }

  const std::size_t rest = n - 4 * full;
  if (rest == 0)
    return;
  // Pad with zero pixels so the unused bits of the last byte stay zero.
  for (std::size_t k = 0; k < 4; ++k)
    codes[k] = k < rest ? quantise(in[4 * full + k], max) : 0;
  store_le(Group::encode(codes), out + full * Group::kBytes, bytes - full * Group::kBytes);
}

std::string format_names(std::string_view separator) {
  std::string names;
  for (const PixelFormatInfo &f : kFormats) {
    if (!names.empty())
      names += separator;
    names += f.name;
  }
  return names;
}

} // namespace

std::span<const PixelFormatInfo> supported_pixel_formats() { return kFormats; }

std::string supported_pixel_format_names() { return format_names(", "); }

Result<const PixelFormatInfo *> find_pixel_format(std::string_view name) {
  for (const PixelFormatInfo &f : kFormats)
    if (f.name == name)
      return &f;
  return Status::error("pixel format '" + std::string(name) +
                       "' is not supported; accepted (case-sensitive GenICam names): " + format_names(", "));
}

std::size_t image_bytes(const PixelFormatInfo &format, int width, int height) {
  if (width <= 0 || height <= 0)
    return 0;
  const std::size_t pixels = std::size_t(width) * std::size_t(height);
  switch (format.layout) {
  case PixelLayout::U8: return pixels;
  case PixelLayout::U16: return pixels * 2;
  case PixelLayout::Packed10Lsb:
  case PixelLayout::Packed12Lsb:
  case PixelLayout::Packed12GigE: return (pixels * std::size_t(format.bits) + 7) / 8;
  }
  return 0;
}

Status decode_mosaic(const PixelFormatInfo &format, std::span<const std::uint8_t> data, int width, int height,
                     ImageF &out) {
  if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide)
    return Status::error(std::string(format.name) + " frame size " + std::to_string(width) + "x" +
                         std::to_string(height) + " is invalid; width and height must be in 1.." +
                         std::to_string(kMaxSide));
  const std::size_t needed = image_bytes(format, width, height);
  if (data.size() < needed)
    return Status::error(std::string(format.name) + " frame of " + std::to_string(width) + "x" +
                         std::to_string(height) + " needs " + std::to_string(needed) + " bytes, got " +
                         std::to_string(data.size()));

  out.resize(width, height);
  const std::size_t n = out.size();
  const std::uint8_t *in = data.data();
  float *o = out.data();
  switch (format.layout) {
  case PixelLayout::U8: decode_u8(in, n, o); break;
  case PixelLayout::U16: decode_u16(in, n, format.bits, o); break;
  case PixelLayout::Packed10Lsb: decode_packed<Packed10Lsb>(in, n, format.bits, o); break;
  case PixelLayout::Packed12Lsb: decode_packed<Packed12Lsb>(in, n, format.bits, o); break;
  case PixelLayout::Packed12GigE: decode_packed<Packed12GigE>(in, n, format.bits, o); break;
  }
  return {};
}

void encode_mosaic(const PixelFormatInfo &format, const ImageF &in, std::vector<std::uint8_t> &out) {
  const std::size_t n = in.size();
  out.resize(image_bytes(format, in.width(), in.height()));
  const float *src = in.data();
  std::uint8_t *dst = out.data();
  const double max = max_code(format.bits);
  switch (format.layout) {
  case PixelLayout::U8:
    for (std::size_t i = 0; i < n; ++i)
      dst[i] = std::uint8_t(quantise(src[i], max));
    break;
  case PixelLayout::U16:
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t v = quantise(src[i], max);
      dst[2 * i] = std::uint8_t(v);
      dst[2 * i + 1] = std::uint8_t(v >> 8);
    }
    break;
  case PixelLayout::Packed10Lsb: encode_packed<Packed10Lsb>(src, n, format.bits, dst); break;
  case PixelLayout::Packed12Lsb: encode_packed<Packed12Lsb>(src, n, format.bits, dst); break;
  case PixelLayout::Packed12GigE: encode_packed<Packed12GigE>(src, n, format.bits, dst); break;
  }
}

} // namespace polar
