#include "core/mosaic_io.h"

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace polar {
namespace {

cv::Mat read_any(const std::string &path, std::string &error) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    error = "'" + path + "' does not exist or is not a regular file";
    return {};
  }
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception &e) {
    error = "'" + path + "' could not be decoded: " + e.what();
    return {};
  }
  if (m.empty())
    error = "'" + path + "' is not an image OpenCV can read (PNG or TIFF expected)";
  return m;
}

template <typename T> void normalise(const cv::Mat &m, double scale, ImageF &out) {
  for (int y = 0; y < m.rows; ++y) {
    const T *src = m.ptr<T>(y);
    float *dst = out.row(y);
    for (int x = 0; x < m.cols; ++x)
      dst[x] = float(double(src[x]) * scale);
  }
}

} // namespace

Result<ImageF> read_mosaic_file(const std::string &path, const MosaicFileOptions &options) {
  std::string error;
  cv::Mat m = read_any(path, error);
  if (m.empty())
    return Status::error(error);
  if (m.channels() != 1)
    return Status::error("'" + path + "' has " + std::to_string(m.channels()) +
                         " channels; a raw mosaic is a single-channel (grayscale) image");
  if (m.cols % 2 || m.rows % 2 || m.cols < 2 || m.rows < 2)
    return Status::error("'" + path + "' is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                         "; a mosaic needs an even width and height of at least 2");
  if (options.bits < 0 || options.bits > 16)
    return Status::error("bits " + std::to_string(options.bits) + " is not in 1..16 (or 0 for the file's depth)");

  ImageF out(m.cols, m.rows);
  switch (m.depth()) {
  case CV_8U: {
    const int bits = options.bits ? options.bits : 8;
    if (bits > 8)
      return Status::error("'" + path + "' is 8-bit but " + std::to_string(bits) + " bits were declared");
    double max_value = 0;
    cv::minMaxLoc(m, nullptr, &max_value);
    if (max_value > (1 << bits) - 1)
      return Status::error("'" + path + "' holds values up to " + std::to_string(int(max_value)) +
                           ", more than " + std::to_string(bits) + " bits allow");
    normalise<std::uint8_t>(m, 1.0 / ((1 << bits) - 1), out);
    break;
  }
  case CV_16U: {
    const int bits = options.bits ? options.bits : 16;
    double max_value = 0;
    cv::minMaxLoc(m, nullptr, &max_value);
    if (max_value > (1 << bits) - 1)
      return Status::error("'" + path + "' holds values up to " + std::to_string(int(max_value)) +
                           ", more than " + std::to_string(bits) + " bits allow (use the right --bits)");
    normalise<std::uint16_t>(m, 1.0 / ((1 << bits) - 1), out);
    break;
  }
  case CV_32F: {
    if (!cv::checkRange(m))
      return Status::error("'" + path + "' contains NaN or infinite values");
    normalise<float>(m, 1.0, out);
    break;
  }
  default:
    return Status::error("'" + path + "' has an unsupported sample type; expected 8-bit, 16-bit or 32-bit float");
  }
  return out;
}

Status write_float_tiff(const std::string &path, const ImageF &plane) {
  const cv::Mat m(plane.height(), plane.width(), CV_32FC1, const_cast<float *>(plane.data()));
  try {
    if (!cv::imwrite(path, m))
      return Status::error("could not write '" + path + "'");
  } catch (const cv::Exception &e) {
    return Status::error("could not write '" + path + "': " + e.what());
  }
  return {};
}

Result<ImageF> read_float_tiff(const std::string &path) {
  std::string error;
  cv::Mat m = read_any(path, error);
  if (m.empty())
    return Status::error(error);
  if (m.type() != CV_32FC1)
    return Status::error("'" + path + "' is not a single-channel 32-bit float image");
  ImageF out(m.cols, m.rows);
  normalise<float>(m, 1.0, out);
  return out;
}

} // namespace polar
