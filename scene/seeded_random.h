#pragma once
// A small deterministic random stream for laying a scene out from its seed (object
// placement, texture discs). Not for per-pixel noise: see counter_rng.h.
#include <cstdint>

#include "scene/counter_rng.h"

namespace polar::scene {

class SeededRandom {
public:
  // `stream` separates independent uses of one seed (e.g. discs vs. sites).
  SeededRandom(std::uint64_t seed, std::uint64_t stream) : state_(hash_words(seed, stream)) {}

  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix64(state_);
  }
  // Uniform in [0, 1).
  float uniform() { return unit_float(next()); }
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), n > 0.
  int below(int n) { return int((next() >> 33) % std::uint64_t(n)); }

private:
  std::uint64_t state_;
};

} // namespace polar::scene
