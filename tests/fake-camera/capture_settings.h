#pragma once
// What polar-fake-camera renders for one frame, as a function of its registers: the
// sensor window, the pixel format and the exposure. Header-only so that a test can
// recompute a received frame bit for bit from the same settings (same scene library,
// same float arithmetic).
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/pixel_format.h"
#include "scene/render.h"
#include "scene/sensor_region.h"

namespace polar::fake_camera {

// GenICam PixelFormat entries the camera offers (polar-fake-camera.xml must agree): PFNC
// codes, and LUCID-style vendor codes for the polarized names (bit 31 over the Mono code;
// bits 16..23 remain the bits per pixel, which ArvGvFakeCamera sizes the payload from).
struct PixelFormatCode {
  std::string_view name;
  std::uint32_t code;
};

inline constexpr std::array<PixelFormatCode, 12> kPixelFormatCodes = {{
    {"Mono8", 0x01080001u},
    {"Mono10", 0x01100003u},
    {"Mono10p", 0x010A0046u},
    {"Mono12", 0x01100005u},
    {"Mono12p", 0x010C0047u},
    {"Mono12Packed", 0x010C0006u},
    {"Mono16", 0x01100007u},
    {"PolarizeMono8", 0x81080001u},
    {"PolarizeMono12", 0x81100005u},
    {"PolarizeMono12p", 0x810C0047u},
    {"PolarizeMono12Packed", 0x810C0006u},
    {"PolarizeMono16", 0x81100007u},
}};

inline std::optional<std::uint32_t> pixel_format_code(std::string_view name) {
  for (const auto &f : kPixelFormatCodes)
    if (f.name == name)
      return f.code;
  return std::nullopt;
}

inline std::optional<std::string_view> pixel_format_name(std::uint32_t code) {
  for (const auto &f : kPixelFormatCodes)
    if (f.code == code)
      return f.name;
  return std::nullopt;
}

inline std::string pixel_format_code_names() {
  std::string names;
  for (const auto &f : kPixelFormatCodes)
    names += (names.empty() ? "" : ", ") + std::string(f.name);
  return names;
}

// Payload bytes as ArvGvFakeCamera computes them (Width * Height * bpp / 8, bpp from the
// code's bits 16..23). Width is a multiple of 4 in our XML, so this is exact.
inline std::size_t aravis_payload_bytes(int width, int height, std::uint32_t code) {
  if (width <= 0 || height <= 0)
    return 0;
  return std::size_t(width) * std::size_t(height) * ((code >> 16) & 0xFF) / 8;
}

// The exposure register value at which the scene is nominally exposed (I_theta <= 1).
inline constexpr double kNominalExposureUs = 10000.0;
// Sensor full well at unity gain (IMX250MZR), for the optional noise model.
inline constexpr float kFullWellElectrons = 10500.0f;
inline constexpr float kReadNoiseElectrons = 2.5f;

struct CaptureSettings {
  scene::SensorRegion region;
  std::uint32_t pixel_format = 0x01080001u; // PFNC code (PixelFormat register)
  std::uint32_t exposure_us = 10000;        // ExposureTime register
  std::uint32_t gain_centi_db = 0;          // Gain register: hundredths of a dB
  bool noise = false;                       // shot + read noise (--noise)
  std::uint64_t noise_seed = 0;             // the scene seed
  scene::SensorImperfections imperfections{}; // --polariser-offsets-deg, --crosstalk

  friend bool operator==(const CaptureSettings &, const CaptureSettings &) = default;

  // Linear analog gain, 10^(dB/20).
  double gain_factor() const { return std::pow(10.0, double(gain_centi_db) / 2000.0); }

  // Brightness relative to the scene's nominal exposure: exposure time times gain. With
  // noise, the gain also shrinks the electrons per full-scale step.
  scene::Exposure exposure() const {
    scene::Exposure e;
    const double gain = gain_factor();
    e.scale = float(double(exposure_us) / kNominalExposureUs * gain);
    e.imperfections = imperfections;
    if (noise) {
      scene::NoiseModel n;
      n.full_scale_electrons = float(double(kFullWellElectrons) / gain);
      n.read_noise_electrons = kReadNoiseElectrons;
      n.seed = noise_seed;
      e.noise = n;
    }
    return e;
  }
};

} // namespace polar::fake_camera
