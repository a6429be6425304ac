#pragma once
// The camera's share of polar.v1.DropCounters, written the same way into every published
// header (pipeline) and every status reply (service). The other fields (processing,
// publishing) are their owners' to fill.
#include "camera/camera_supervisor.h"
#include "polar/v1/frame.pb.h"

namespace polar::camera {

// Sets incomplete_buffers, buffer_timeouts, buffer_underruns, buffer_errors (size
// mismatch + other failed statuses), queue_full, frame_id_gaps (frames the camera sent
// that never arrived) and rejected_frames.
void fill_camera_drops(const CameraCounters &counters, v1::DropCounters &drops);

} // namespace polar::camera
