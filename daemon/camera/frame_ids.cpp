#include "camera/frame_ids.h"

namespace polar::camera {

namespace {

bool is_short_id(std::uint64_t id) { return id >= 1 && id <= kFrameIdPeriod; }

} // namespace

bool frame_id_ahead(std::uint64_t last, std::uint64_t id) {
  if (is_short_id(last) && is_short_id(id)) {
    const std::uint64_t d = (id + kFrameIdPeriod - last) % kFrameIdPeriod;
    return d >= 1 && d < (kFrameIdPeriod + 1) / 2;
  }
  return id > last;
}

std::uint64_t frame_ids_skipped(std::uint64_t last, std::uint64_t id) {
  if (!frame_id_ahead(last, id))
    return 0;
  if (is_short_id(last) && is_short_id(id))
    return (id + kFrameIdPeriod - last) % kFrameIdPeriod - 1;
  return id - last - 1;
}

std::uint64_t FrameIdGaps::next(std::uint64_t id, std::uint64_t session, double seconds_since_last,
                                double frame_rate) {
  std::uint64_t lost = 0;
  if (id != 0 && last_id_ != 0) {
    const std::uint64_t skipped = frame_ids_skipped(last_id_, id);
    if (session == last_session_)
      lost = skipped;
    else if (frame_rate > 0 && seconds_since_last >= 0 && double(skipped) <= 2.0 * seconds_since_last * frame_rate + 8)
      lost = skipped;
  }
  if (id != 0) {
    last_id_ = id;
    last_session_ = session;
  }
  return lost;
}

} // namespace polar::camera
