#include "views/snapshot_files.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <utility>

#include "core/mosaic_io.h"
#include "views/json_text.h"
#include "views/preview_images.h"

namespace polar::views {
namespace {

// The sensor codes as a 16-bit greyscale PNG (PNG keeps all 16 bits; viewers show it dark
// for a 12-bit sensor, which is what the codes are).
Status add_raw_png(const ImageU16 &codes, EncodedFiles &out) {
  const cv::Mat raw(codes.height(), codes.width(), CV_16UC1, const_cast<std::uint16_t *>(codes.data()));
  std::vector<std::uint8_t> png;
  try {
    if (cv::imencode(".png", raw, png)) {
      out.emplace_back("raw.png", std::move(png));
      return {};
    }
  } catch (const cv::Exception &e) {
    return Status::error(std::string("could not encode raw.png: ") + e.what());
  }
  return Status::error("could not encode raw.png");
}

} // namespace

Result<EncodedFiles> snapshot_files(const SnapshotImages &images) {
  EncodedFiles out;
  if (images.raw_codes && !images.raw_codes->empty())
    if (auto s = add_raw_png(*images.raw_codes, out); !s.ok())
      return s;
  const PolarPlanes &p = images.planes;
  for (const auto &[name, plane] : {std::pair<const char *, const ImageF *>{"intensity.tiff", &p.s0},
                                    {"aolp.tiff", &p.aolp},
                                    {"dolp.tiff", &p.dolp},
                                    {"s1.tiff", &p.s1},
                                    {"s2.tiff", &p.s2},
                                    {"aolp_sigma.tiff", &p.aolp_sigma}}) {
    if (plane->empty())
      continue;
    auto tiff = encode_float_tiff(*plane);
    if (!tiff.ok())
      return Status::error(std::string("could not encode ") + name + ": " + tiff.message());
    out.emplace_back(name, std::move(tiff).value());
  }
  if (!p.validity.empty()) {
    auto png = encode_u8_png(p.validity);
    if (!png.ok())
      return Status::error("could not encode validity.png: " + png.message());
    out.emplace_back("validity.png", std::move(png).value());
  }
  if (!p.s0.empty() && !p.aolp.empty() && !p.dolp.empty()) {
    auto previews = encode_previews(p);
    if (!previews.ok())
      return previews.status();
    for (auto &file : *previews)
      out.push_back(std::move(file));
  }
  const std::string metadata = json_of(images.header);
  out.emplace_back("metadata.json", std::vector<std::uint8_t>(metadata.begin(), metadata.end()));
  return out;
}

} // namespace polar::views
