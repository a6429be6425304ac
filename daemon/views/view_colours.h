#pragma once
// The one colour mapping of each view (views/view_pictures.h), as an 8-bit BGR picture for
// OpenCV's encoders: the PNG previews (views/preview_images.h) and the web view's JPEGs
// (views/view_pictures.h) both render through here, so they show the same colours.
#include <opencv2/core.hpp>

#include "core/polar_planes.h"
#include "core/status.h"
#include "views/view_pictures.h"

namespace polar::views {

// Empty unless the planes the view needs (s0; aolp; dolp; all three for the composite) are
// present and of one size: the error names the missing or mismatched plane.
Status check_view_planes(const PolarPlanes &planes, View view);

// The view at the planes' size, CV_8UC3 (BGR) — CV_8UC1 for the intensity view, whose
// grey needs one channel. The planes must have passed check_view_planes().
cv::Mat render_view(const PolarPlanes &planes, View view);

} // namespace polar::views
