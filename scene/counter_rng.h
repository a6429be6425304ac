#pragma once
// Counter-based random numbers: every value is a pure function of (key, counter), so a
// frame's noise is the same whichever thread renders which rows, and a region of
// interest draws exactly the noise the full sensor would at those pixels.
#include <cstdint>

namespace polar::scene {

// A 64-bit finaliser with full avalanche (the SplitMix64 output function), used as a
// hash: nearby counters give unrelated outputs.
inline constexpr std::uint64_t mix64(std::uint64_t z) {
  z ^= z >> 30;
  z *= 0xbf58476d1ce4e5b9ULL;
  z ^= z >> 27;
  z *= 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return z;
}

// Hash of several words; order matters.
inline constexpr std::uint64_t hash_words(std::uint64_t a, std::uint64_t b) {
  return mix64(mix64(a + 0x9e3779b97f4a7c15ULL) ^ (b + 0x632be59bd9b4e019ULL));
}
inline constexpr std::uint64_t hash_words(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return hash_words(hash_words(a, b), c);
}

// Uniform float in [0, 1) from the top 24 bits of a hash.
inline constexpr float unit_float(std::uint64_t h) { return float(h >> 40) * (1.0f / 16777216.0f); }

// Noise for one frame: a standard-normal-like value per sensor pixel.
class PixelNoise {
public:
  PixelNoise(std::uint64_t seed, std::uint64_t frame) : key_(hash_words(seed, frame, 0x6e6f697365ULL)) {}

  // Approximately N(0, 1): the sum of four 16-bit uniforms (Irwin-Hall, n = 4) scaled to
  // unit variance. Its tails stop at +-3.46 sigma, which is fine for sensor noise and
  // far cheaper than Box-Muller's log/sqrt/cos.
  float normal(int sensor_x, int sensor_y) const {
    const std::uint64_t counter = (std::uint64_t(std::uint32_t(sensor_y)) << 32) | std::uint32_t(sensor_x);
    const std::uint64_t h = mix64(key_ ^ (counter * 0x9e3779b97f4a7c15ULL));
    const std::uint32_t sum = std::uint32_t(h & 0xffff) + std::uint32_t((h >> 16) & 0xffff) +
                              std::uint32_t((h >> 32) & 0xffff) + std::uint32_t(h >> 48);
    // mean of sum = 2 * 65535, variance = 4 * (65536^2 - 1) / 12
    constexpr float kScale = 1.7320508f / 65536.0f; // sqrt(3) / 65536
    return (float(sum) - 131070.0f) * kScale;
  }

private:
  std::uint64_t key_;
};

} // namespace polar::scene
