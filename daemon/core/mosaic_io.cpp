#include "core/mosaic_io.h"

#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/input_file.h"
#include "core/staged_files.h"

namespace polar {
namespace {

// The header is checked before OpenCV sees the file: imread allocates and decodes what the
// header declares up to OPENCV_IO_MAX_IMAGE_PIXELS (2^30 by default in Debian's OpenCV 4.6,
// and read when the library loads: a setenv() in main comes too late, tried). The check and
// the decode use one open file. `single_channel` says what a file must be when it declares
// more than one channel.
cv::Mat read_any(const std::string &path, const ImageLimits &limits, const std::string &single_channel,
                 std::string &error) {
  auto file = InputFile::open(path, "image");
  if (!file.ok()) {
    error = file.message();
    return {};
  }
  const int fd = file->fd();
  auto header = check_image_fd(fd, path, limits);
  if (!header.ok()) {
    error = header.message();
    return {};
  }
  if (header->channels != 1) {
    error = "'" + path + "' has " + std::to_string(header->channels) + " channels; " + single_channel;
    return {};
  }
  // OpenCV decodes the file that was checked, not whatever the path names by now.
  const std::string self = "/proc/self/fd/" + std::to_string(fd);
  std::error_code ec;
  const std::string source = std::filesystem::exists(self, ec) ? self : path;
  cv::Mat m;
  try {
    m = cv::imread(source, cv::IMREAD_UNCHANGED);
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

constexpr const char *kSingleChannelMosaic = "a raw mosaic is a single-channel (grayscale) image";

// The checks of a decoded mosaic and its normalisation, for a file and for bytes alike.
Result<ImageF> mosaic_from(const cv::Mat &m, const std::string &path, const MosaicFileOptions &options) {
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

} // namespace

Result<ImageF> read_mosaic_file(const std::string &path, const MosaicFileOptions &options) {
  std::string error;
  cv::Mat m = read_any(path, options.limits, kSingleChannelMosaic, error);
  if (m.empty())
    return Status::error(error);
  return mosaic_from(m, path, options);
}

Result<ImageF> decode_mosaic(std::span<const std::uint8_t> bytes, const std::string &origin,
                             const MosaicFileOptions &options) {
  auto header = check_image_header(bytes, origin, options.limits);
  if (!header.ok())
    return header.status();
  if (header->channels != 1)
    return Status::error("'" + origin + "' has " + std::to_string(header->channels) + " channels; " +
                         kSingleChannelMosaic);
  if (bytes.size() > std::size_t(std::numeric_limits<int>::max())) // cv::Mat counts in int
    return Status::error("'" + origin + "' is " + std::to_string(bytes.size()) + " bytes, more than can be decoded");
  cv::Mat m;
  try {
    const cv::Mat buffer(1, int(bytes.size()), CV_8UC1, const_cast<std::uint8_t *>(bytes.data()));
    m = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception &e) {
    return Status::error("'" + origin + "' could not be decoded: " + e.what());
  }
  if (m.empty())
    return Status::error("'" + origin + "' is not an image OpenCV can read (PNG or TIFF expected)");
  return mosaic_from(m, origin, options);
}

namespace {

// `m` as the bytes of an image file of `extension`; `what` names it in errors.
Result<std::vector<std::uint8_t>> encode_image(const cv::Mat &m, const char *extension, const std::string &what) {
  std::vector<std::uint8_t> bytes;
  try {
    if (!cv::imencode(extension, m, bytes))
      return Status::error("OpenCV could not encode a " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + " " +
                           what);
  } catch (const cv::Exception &e) {
    return Status::error("OpenCV could not encode a " + what + ": " + e.what());
  }
  return bytes;
}

} // namespace

Result<std::vector<std::uint8_t>> encode_float_tiff(const ImageF &plane) {
  return encode_image(cv::Mat(plane.height(), plane.width(), CV_32FC1, const_cast<float *>(plane.data())), ".tiff",
                      "float TIFF");
}

Result<std::vector<std::uint8_t>> encode_u8_png(const ImageU8 &plane) {
  return encode_image(cv::Mat(plane.height(), plane.width(), CV_8UC1, const_cast<std::uint8_t *>(plane.data())),
                      ".png", "8-bit PNG");
}

// Encoded in memory and written by write_file_atomically, whose every write is checked:
// imwrite's TIFF writer does not report a failed final flush (TIFFClose returns nothing).
Status write_float_tiff(const std::string &path, const ImageF &plane) {
  auto bytes = encode_float_tiff(plane);
  if (!bytes.ok())
    return Status::error("could not write '" + path + "': " + bytes.message());
  return write_file_atomically(path, *bytes);
}

Result<ImageF> read_float_tiff(const std::string &path, const ImageLimits &limits) {
  std::string error;
  cv::Mat m = read_any(path, limits, "a single-channel 32-bit float image is expected", error);
  if (m.empty())
    return Status::error(error);
  if (m.type() != CV_32FC1)
    return Status::error("'" + path + "' is not a single-channel 32-bit float image");
  ImageF out(m.cols, m.rows);
  normalise<float>(m, 1.0, out);
  return out;
}

} // namespace polar
