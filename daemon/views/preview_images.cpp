#include "views/preview_images.h"

#include <opencv2/imgcodecs.hpp>
#include <string>
#include <utility>

#include "views/view_colours.h"

namespace polar::views {
namespace {

Status encode(const std::string &name, const cv::Mat &m, EncodedFiles &out) {
  std::vector<std::uint8_t> bytes;
  try {
    if (cv::imencode(".png", m, bytes)) {
      out.emplace_back(name, std::move(bytes));
      return {};
    }
  } catch (const cv::Exception &e) {
    return Status::error("could not encode " + name + ": " + e.what());
  }
  return Status::error("could not encode " + name);
}

} // namespace

Result<EncodedFiles> encode_previews(const PolarPlanes &planes) {
  if (auto s = check_view_planes(planes, View::Composite); !s.ok())
    return Status::error("cannot make the previews: " + s.message());
  EncodedFiles out;
  for (auto [name, view] : {std::pair{"intensity.png", View::Intensity},
                            {"aolp.png", View::Aolp},
                            {"dolp.png", View::Dolp},
                            {"composite.png", View::Composite}})
    if (auto s = encode(name, render_view(planes, view), out); !s.ok())
      return s;
  return out;
}

} // namespace polar::views
