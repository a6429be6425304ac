#include "preview_images.h"

#include <algorithm>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>


namespace polarctl {
namespace {

cv::Mat wrap(const polar::ImageF &p) {
  return cv::Mat(p.height(), p.width(), CV_32FC1, const_cast<float *>(p.data()));
}

// Percentile of a plane from a strided sample, robust to a few hot pixels.
float percentile(const polar::ImageF &p, double q) {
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

cv::Mat intensity_u8(const polar::ImageF &s0) {
  const float top = std::max(percentile(s0, 0.995), 1e-6f);
  cv::Mat out;
  wrap(s0).convertTo(out, CV_8U, 255.0 / top);
  return out;
}

cv::Mat hsv_to_bgr(const cv::Mat &h, const cv::Mat &s, const cv::Mat &v) {
  cv::Mat hsv, bgr;
  cv::merge(std::vector<cv::Mat>{h, s, v}, hsv);
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr;
}

polar::Status encode(const std::string &name, const cv::Mat &m, EncodedFiles &out) {
  std::vector<std::uint8_t> bytes;
  try {
    if (cv::imencode(".png", m, bytes)) {
      out.emplace_back(name, std::move(bytes));
      return {};
    }
  } catch (const cv::Exception &e) {
    return polar::Status::error("could not encode " + name + ": " + e.what());
  }
  return polar::Status::error("could not encode " + name);
}

} // namespace

polar::Result<EncodedFiles> encode_previews(const polar::PolarPlanes &planes) {
  const cv::Mat value = intensity_u8(planes.s0);
  // OpenCV's 8-bit hue runs 0..180 for 0..360°; AoLP's period is 180°, so map [-pi/2, pi/2) onto a full turn.
  cv::Mat hue;
  wrap(planes.aolp).convertTo(hue, CV_8U, 180.0 / std::numbers::pi, 90.0);
  cv::Mat dolp8;
  wrap(planes.dolp).convertTo(dolp8, CV_8U, 255.0);
  const cv::Mat full(value.size(), CV_8U, cv::Scalar(255));
  cv::Mat dolp_colour;
  cv::applyColorMap(dolp8, dolp_colour, cv::COLORMAP_VIRIDIS);

  EncodedFiles out;
  for (auto [name, image] : {std::pair<const char *, cv::Mat>{"intensity.png", value},
                             {"aolp.png", hsv_to_bgr(hue, full, full)},
                             {"dolp.png", dolp_colour},
                             {"composite.png", hsv_to_bgr(hue, dolp8, value)}})
    if (auto s = encode(name, image, out); !s.ok())
      return s;
  return out;
}

} // namespace polarctl
