#pragma once
// A camera feature request's error as the control socket's Error (codes of control.proto).
#include "camera/camera_features.h"
#include "control/completion.h"

namespace polar {

control::ControlError to_control_error(const camera::FeatureError &error);

} // namespace polar
