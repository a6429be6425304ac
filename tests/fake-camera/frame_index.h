#pragma once
// How a receiver recovers the scene frame index that polar-fake-camera rendered into a
// frame, from the frame's GigE Vision frame id (GVSP block id, arv_buffer_get_frame_id).
//
// The camera numbers the frames it produces 0, 1, 2, ... from process start (acquisition
// stops and starts do not reset the count; frames dropped by --lost-ratio or a stall still
// use up their index; --frame-id-jump skips indices once). Frame `index` shows scene frame
// `index` and travels with GVSP frame id
//     frame_id = 1 + (65400 + index) mod 65535,
// i.e. the ids run 65401, ..., 65535, 1, 2, ... : 16-bit GVSP 1.x ids skip the reserved 0,
// and the first id is ArvGvFakeCamera's own (it starts at 65401 to expose wrap bugs soon).
// A frame id therefore fixes the index modulo 65535; a receiver that sees at least one
// frame per 65535 (36 minutes at 30 fps) unwraps it exactly with FrameIndexUnwrapper.
// The camera also publishes the index of the frame it produced last in the GenICam feature
// PolarFrameIndex.
#include <cstdint>
#include <optional>

namespace polar::fake_camera {

inline constexpr std::uint64_t kFrameIdPeriod = 65535; // ids 1..65535
inline constexpr std::uint64_t kFrameIdOfIndexZero = 65401;

inline constexpr std::uint16_t frame_id_for_index(std::uint64_t index) {
  return std::uint16_t(1 + (kFrameIdOfIndexZero - 1 + index % kFrameIdPeriod) % kFrameIdPeriod);
}

// The smallest index with this frame id (exact for the first 65535 frames). Ids outside
// 1..65535 are not produced by the camera; they yield nullopt.
inline constexpr std::optional<std::uint64_t> first_index_for_frame_id(std::uint64_t frame_id) {
  if (frame_id < 1 || frame_id > kFrameIdPeriod)
    return std::nullopt;
  return (frame_id - 1 + kFrameIdPeriod - (kFrameIdOfIndexZero - 1)) % kFrameIdPeriod;
}

// Unwraps the ids of a stream of received frames into full indices: each id maps to the
// index congruent to it that is nearest to (and, on ties, after) the previous one.
class FrameIndexUnwrapper {
public:
  std::optional<std::uint64_t> index_for(std::uint64_t frame_id) {
    const std::optional<std::uint64_t> base = first_index_for_frame_id(frame_id);
    if (!base)
      return std::nullopt;
    if (!last_) {
      last_ = *base;
      return last_;
    }
    // Candidates base + k*period around the last index; pick the nearest one.
    const std::uint64_t period = kFrameIdPeriod;
    const std::uint64_t k = *last_ / period;
    std::uint64_t best = *base + k * period;
    for (std::uint64_t kk : {k == 0 ? k : k - 1, k + 1}) {
      const std::uint64_t c = *base + kk * period;
      if (distance(c, *last_) < distance(best, *last_) || (distance(c, *last_) == distance(best, *last_) && c > best))
        best = c;
    }
    last_ = best;
    return last_;
  }

private:
  static std::uint64_t distance(std::uint64_t a, std::uint64_t b) { return a > b ? a - b : b - a; }
  std::optional<std::uint64_t> last_;
};

} // namespace polar::fake_camera
