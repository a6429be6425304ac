#pragma once
// Camera frame ids (GVSP block ids) and what a gap between two of them means. GigE Vision
// 1.x ids are 16 bit, 1..65535, wrapping to 1 (0 is reserved); extended (64-bit) ids
// only grow. "Ahead" allows for the wrap: a 16-bit id is ahead when it is 1..32767 past
// the last one modulo 65535.
#include <cstdint>

namespace polar::camera {

inline constexpr std::uint64_t kFrameIdPeriod = 65535; // 16-bit GVSP ids 1..65535

// Whether `id` comes after `last` (the same id is not ahead).
bool frame_id_ahead(std::uint64_t last, std::uint64_t id);

// How many ids lie strictly between `last` and `id` when `id` is ahead (frames the camera
// numbered that never arrived), else 0.
std::uint64_t frame_ids_skipped(std::uint64_t last, std::uint64_t id);

// Counts the frames a camera sent that never arrived, from the ids of those that did (good
// or not). Within one session every skipped id is a lost frame. Across sessions (a
// reconnect, a new camera worker) the camera may have restarted and numbered its frames
// anew, so a skip counts only when it is what the time since the last frame explains at
// the frame rate (twice that, plus 8, for the camera's own jitter); otherwise nothing is
// counted, never a made-up loss.
class FrameIdGaps {
public:
  // The frames lost before `id`. `seconds_since_last`: time since the previous id was seen;
  // `frame_rate`: the camera's, 0 if unknown (then nothing is counted across sessions).
  std::uint64_t next(std::uint64_t id, std::uint64_t session, double seconds_since_last, double frame_rate);

private:
  std::uint64_t last_id_ = 0, last_session_ = 0;
};

} // namespace polar::camera
