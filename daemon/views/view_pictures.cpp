#include "views/view_pictures.h"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "views/view_colours.h"

namespace polar::views {

const char *view_name(View view) {
  switch (view) {
  case View::Composite: return "composite";
  case View::Intensity: return "intensity";
  case View::Aolp: return "aolp";
  case View::Dolp: return "dolp";
  }
  return "?";
}

std::optional<View> parse_view(std::string_view name) {
  for (View v : kAllViews)
    if (name == view_name(v))
      return v;
  return std::nullopt;
}

Result<std::vector<std::uint8_t>> encode_view_jpeg(const PolarPlanes &planes, View view, int quality) {
  if (quality < 1 || quality > 100)
    return Status::error("JPEG quality " + std::to_string(quality) + " is outside 1..100");
  if (auto s = check_view_planes(planes, view); !s.ok())
    return s;
  std::vector<std::uint8_t> bytes;
  // Baseline (not progressive): every browser shows an MJPEG part as it arrives.
  const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, quality, cv::IMWRITE_JPEG_PROGRESSIVE, 0};
  try {
    if (cv::imencode(".jpg", render_view(planes, view), bytes, params))
      return bytes;
  } catch (const cv::Exception &e) {
    return Status::error(std::string("could not encode the ") + view_name(view) + " view as JPEG: " + e.what());
  }
  return Status::error(std::string("could not encode the ") + view_name(view) + " view as JPEG");
}

void make_pictures_on_calling_thread() { cv::setNumThreads(0); }

} // namespace polar::views
