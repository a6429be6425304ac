#include "camera/drop_counters.h"

namespace polar::camera {

void fill_camera_drops(const CameraCounters &counters, v1::DropCounters &drops) {
  drops.set_incomplete_buffers(counters.frames_incomplete);
  drops.set_buffer_timeouts(counters.frames_timeout);
  drops.set_buffer_underruns(counters.stream_underruns);
  drops.set_buffer_errors(counters.frames_mismatch + counters.frames_other);
  drops.set_queue_full(counters.frames_dropped);
  drops.set_frame_id_gaps(counters.frames_missing);
  drops.set_rejected_frames(counters.frames_rejected);
}

} // namespace polar::camera
