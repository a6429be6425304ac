#pragma once
// The [camera] config key behind each writable allow-listed feature (camera_features.h).
// A value a client sets at run time is recorded in the config the camera is opened with, so
// a reconnect, or a new camera worker, opens the camera as the client left it; a reload or
// a restart of polard starts from the file again (config/polard.conf.example, [camera]).
#include <string_view>

#include "camera/camera_features.h"
#include "config/daemon_config.h"

namespace polar::camera {

// Records `value`, as the camera reported it after the set, into the key of `feature`.
// Returns false (and changes nothing) for a feature without a key or a value of another type.
bool record_feature_set(CameraConfig &config, std::string_view feature, const FeatureValue &value);

} // namespace polar::camera
