#pragma once
// [camera] trigger written to a camera at every open (docs/timing.md): TriggerSelector
// FrameStart, TriggerMode, TriggerSource, TriggerActivation and TriggerDelay, checked against
// what the camera offers so that a line, an edge or a delay it cannot do is an error naming
// the key and the camera's entries, never a camera that silently free-runs.
#include "config/daemon_config.h"
#include "core/status.h"

typedef struct _ArvCamera ArvCamera;

namespace polar::camera {

// Free: TriggerMode Off for FrameStart (a camera another tool left triggered streams again);
// a camera without TriggerMode is then fine. Software/Hardware: the source, edge and delay,
// then TriggerMode On.
Status apply_trigger(ArvCamera *camera, const TriggerConfig &trigger);

// The camera's TriggerSource for a mode: "Software", the line, or "" (free).
std::string trigger_source_of(const TriggerConfig &trigger);

} // namespace polar::camera
