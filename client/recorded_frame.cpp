#include "recorded_frame.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/image_header.h"
#include "core/staged_files.h"

#include "frame_subscriber.h"
#include "views/json_text.h"

namespace polarctl {
namespace {

template <typename T> double stored_at(const std::uint8_t *data, std::size_t i) {
  T v;
  std::memcpy(&v, data + i * sizeof(T), sizeof(T)); // parts have no alignment guarantee
  return double(v);
}

} // namespace

std::string recorded_frame_name(std::uint64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame%06llu", static_cast<unsigned long long>(index));
  return name;
}

polar::Result<RawCodes> raw_codes(const polar::v1::FrameHeader &header, const polar::v1::PlaneDescriptor &d,
                                  const zmq::message_t &part) {
  const std::size_t size = dtype_size(d.dtype());
  const std::size_t n = std::size_t(d.width()) * d.height();
  if (size == 0 || part.size() != n * size || n == 0)
    return polar::Status::error("raw plane: " + std::to_string(part.size()) + " bytes do not fit its descriptor (" +
                                std::to_string(d.width()) + "x" + std::to_string(d.height()) + ", dtype " +
                                std::to_string(int(d.dtype())) + ")");
  if (n > polar::kDefaultMaxImagePixels)
    return polar::Status::error("raw plane: " + std::to_string(d.width()) + "x" + std::to_string(d.height()) +
                                " is more than the limit of " + std::to_string(polar::kDefaultMaxImagePixels) +
                                " pixels for a recorded frame (what polarctl demosaic reads by default)");
  if (d.scale() == 0)
    return polar::Status::error("raw plane: descriptor has scale 0 (malformed)");
  RawCodes out;
  out.width = int(d.width());
  out.height = int(d.height());
  out.bits = d.dtype() == polar::v1::PLANE_DTYPE_U8 ? 8 : int(header.pixel_bits());
  if (out.bits < 1 || out.bits > 16)
    return polar::Status::error("raw plane: header pixel_bits " + std::to_string(header.pixel_bits()) +
                                " is outside 1..16");
  const double full = double((1u << out.bits) - 1u);
  const auto *data = static_cast<const std::uint8_t *>(part.data());
  out.codes.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    double stored = 0;
    switch (d.dtype()) {
    case polar::v1::PLANE_DTYPE_F32: stored = stored_at<float>(data, i); break;
    case polar::v1::PLANE_DTYPE_U16: stored = stored_at<std::uint16_t>(data, i); break;
    default: stored = stored_at<std::uint8_t>(data, i); break;
    }
    const double code = std::round((stored * d.scale() + d.offset()) * full);
    out.codes[i] = std::uint16_t(std::clamp(std::isfinite(code) ? code : 0.0, 0.0, full));
  }
  return out;
}

polar::Result<std::vector<float>> plane_values(const std::string &name, const polar::v1::PlaneDescriptor &d,
                                               const zmq::message_t &part) {
  const std::string what = "plane " + name + " (" + std::to_string(d.width()) + "x" + std::to_string(d.height()) +
                           ", dtype " + std::to_string(int(d.dtype())) + ")";
  const std::size_t size = dtype_size(d.dtype());
  if (size == 0)
    return polar::Status::error(what + ": unknown dtype");
  const std::uint64_t n = std::uint64_t(d.width()) * d.height(); // < 2^64: two 32-bit factors
  if (n == 0)
    return polar::Status::error(what + ": empty");
  if (n > polar::kDefaultMaxImagePixels) // before n * size, which could overflow
    return polar::Status::error(what + ": more than the limit of " + std::to_string(polar::kDefaultMaxImagePixels) +
                                " pixels");
  if (d.byte_size() != n * size || part.size() != n * size)
    return polar::Status::error(what + ": byte_size " + std::to_string(d.byte_size()) + " and a part of " +
                                std::to_string(part.size()) + " bytes, not " + std::to_string(n * size));
  if (d.scale() == 0 || !std::isfinite(d.scale()) || !std::isfinite(d.offset()))
    return polar::Status::error(what + ": scale " + std::to_string(d.scale()) + ", offset " +
                                std::to_string(d.offset()) + " (malformed)");
  const auto *data = static_cast<const std::uint8_t *>(part.data());
  std::vector<float> out(n);
  if (d.dtype() == polar::v1::PLANE_DTYPE_F32 && d.scale() == 1 && d.offset() == 0) {
    std::memcpy(out.data(), data, n * sizeof(float)); // the usual case: the values as sent
    return out;
  }
  for (std::size_t i = 0; i < n; ++i) {
    double stored = 0;
    switch (d.dtype()) {
    case polar::v1::PLANE_DTYPE_F32: stored = stored_at<float>(data, i); break;
    case polar::v1::PLANE_DTYPE_U16: stored = stored_at<std::uint16_t>(data, i); break;
    default: stored = stored_at<std::uint8_t>(data, i); break;
    }
    out[i] = float(stored * d.scale() + d.offset());
  }
  return out;
}

std::string json_string(const std::string &text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\u%04x", unsigned(static_cast<unsigned char>(c)));
      out += esc;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

polar::Status write_recorded_frame(const std::string &dir, const std::string &name, const std::string &topic,
                                   const polar::v1::FrameHeader &header, const RawCodes &raw) {
  const std::string frame_dir = dir + "/" + name;
  std::error_code ec;
  std::filesystem::create_directories(frame_dir, ec);
  if (ec)
    return polar::Status::error("cannot create '" + frame_dir + "': " + ec.message());
  if (raw.width <= 0 || raw.height <= 0 || raw.codes.size() != std::size_t(raw.width) * std::size_t(raw.height))
    return polar::Status::error("recorded frame '" + frame_dir + "': " + std::to_string(raw.codes.size()) +
                                " codes do not fill " + std::to_string(raw.width) + "x" + std::to_string(raw.height));
  const cv::Mat mosaic(raw.height, raw.width, CV_16UC1, const_cast<std::uint16_t *>(raw.codes.data()));
  std::vector<std::uint8_t> png;
  try {
    // Fast compression: recording must keep up with the stream; PNG stays lossless.
    if (!cv::imencode(".png", mosaic, png, {cv::IMWRITE_PNG_COMPRESSION, 1}))
      return polar::Status::error("could not write '" + frame_dir + "/mosaic.png': OpenCV could not encode it");
  } catch (const cv::Exception &e) {
    return polar::Status::error("could not write '" + frame_dir + "/mosaic.png': " + e.what());
  }
  // training/recorded.py reads "bits" and "phase" ("dx,dy", FrameHeader.mosaic_phase's
  // convention); the full header rides along for offline reprocessing.
  std::ostringstream meta;
  meta << "{\n  \"bits\": " << raw.bits << ",\n  \"phase\": \"" << header.mosaic_phase().dx() << ","
       << header.mosaic_phase().dy() << "\",\n  \"topic\": " << json_string(topic)
       << ",\n  \"header\": " << polar::views::json_of(header, true) << "\n}\n";
  const std::string text = meta.str();
  // Both files appear together or not at all, each complete (core/staged_files.h): a full
  // disk during a recording leaves no truncated mosaic.png that looks like a frame.
  polar::StagedFiles files(frame_dir);
  if (auto s = files.add("mosaic.png", png); !s.ok())
    return s;
  if (auto s = files.add("meta.json", {reinterpret_cast<const std::uint8_t *>(text.data()), text.size()}); !s.ok())
    return s;
  return files.commit();
}

} // namespace polarctl
