#include "views/view_colours.h"

#include <algorithm>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace polar::views {
namespace {

cv::Mat wrap(const ImageF &p) { return cv::Mat(p.height(), p.width(), CV_32FC1, const_cast<float *>(p.data())); }

// Percentile of a plane from a strided sample, robust to a few hot pixels.
float percentile(const ImageF &p, double q) {
  std::vector<float> sample;
  const std::size_t step = std::max<std::size_t>(1, p.size() / 200000);
  for (std::size_t i = 0; i < p.size(); i += step)
    sample.push_back(p.data()[i]);
  if (sample.empty())
    return 1.0f;
  auto nth = sample.begin() + std::ptrdiff_t(q * double(sample.size() - 1));
  std::nth_element(sample.begin(), nth, sample.end());
  return *nth;
}

// Grey: S0 stretched so that its 99.5th percentile is white.
cv::Mat intensity_u8(const ImageF &s0) {
  const float top = std::max(percentile(s0, 0.995), 1e-6f);
  cv::Mat out;
  wrap(s0).convertTo(out, CV_8U, 255.0 / top);
  return out;
}

// OpenCV's 8-bit hue runs 0..180 for 0..360°; AoLP's period is 180°, so [-pi/2, pi/2) maps
// onto a full turn: -90° red, -45° yellow-green, 0° cyan, 45° violet.
cv::Mat aolp_hue(const ImageF &aolp) {
  cv::Mat hue;
  wrap(aolp).convertTo(hue, CV_8U, 180.0 / std::numbers::pi, 90.0);
  return hue;
}

// DoLP 0..1 as 0..255 (saturating).
cv::Mat dolp_u8(const ImageF &dolp) {
  cv::Mat out;
  wrap(dolp).convertTo(out, CV_8U, 255.0);
  return out;
}

cv::Mat hsv_to_bgr(const cv::Mat &h, const cv::Mat &s, const cv::Mat &v) {
  cv::Mat hsv, bgr;
  cv::merge(std::vector<cv::Mat>{h, s, v}, hsv);
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr;
}

std::string size_of(const ImageF &p) { return std::to_string(p.width()) + "x" + std::to_string(p.height()); }

} // namespace

Status check_view_planes(const PolarPlanes &planes, View view) {
  std::vector<std::pair<const char *, const ImageF *>> needed;
  switch (view) {
  case View::Composite: needed = {{"s0", &planes.s0}, {"aolp", &planes.aolp}, {"dolp", &planes.dolp}}; break;
  case View::Intensity: needed = {{"s0", &planes.s0}}; break;
  case View::Aolp: needed = {{"aolp", &planes.aolp}}; break;
  case View::Dolp: needed = {{"dolp", &planes.dolp}}; break;
  }
  for (const auto &[name, plane] : needed)
    if (plane->empty())
      return Status::error(std::string("the ") + view_name(view) + " view needs the " + name +
                           " plane, which is absent (empty)");
  for (const auto &[name, plane] : needed)
    if (plane->width() != needed.front().second->width() || plane->height() != needed.front().second->height())
      return Status::error(std::string("the ") + view_name(view) + " view needs planes of one size: " + name + " is " +
                           size_of(*plane) + ", " + needed.front().first + " is " + size_of(*needed.front().second));
  return {};
}

cv::Mat render_view(const PolarPlanes &planes, View view) {
  switch (view) {
  case View::Composite: return hsv_to_bgr(aolp_hue(planes.aolp), dolp_u8(planes.dolp), intensity_u8(planes.s0));
  case View::Intensity: return intensity_u8(planes.s0);
  case View::Aolp: {
    cv::Mat hue = aolp_hue(planes.aolp);
    const cv::Mat full(hue.size(), CV_8U, cv::Scalar(255));
    return hsv_to_bgr(hue, full, full);
  }
  case View::Dolp: {
    cv::Mat colour;
    cv::applyColorMap(dolp_u8(planes.dolp), colour, cv::COLORMAP_VIRIDIS);
    return colour;
  }
  }
  return {};
}

} // namespace polar::views
