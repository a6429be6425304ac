#include "scene/lcd_screen_file.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/image_header.h"
#include "core/input_file.h"

namespace polar::scene {
namespace {

constexpr std::string_view kMagic = "polard-lcd-screen";
constexpr std::string_view kFormatVersion = "1";

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t'))
      ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t')
      ++i;
    if (i > start)
      words.push_back(line.substr(start, i - start));
  }
  return words;
}

// At most 40 characters of a hostile value, printable ASCII only, for messages.
std::string shown(std::string_view value) {
  std::string s;
  for (char c : value.substr(0, 40))
    s += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (value.size() > 40)
    s += "...";
  return s;
}

Status line_error(int line, std::string_view field, const std::string &what) {
  return Status::error("line " + std::to_string(line) + " (" + std::string(field) + "): " + what);
}

std::string join(const std::vector<std::string_view> &words) {
  std::string s;
  for (auto w : words)
    s += (s.empty() ? "" : " ") + std::string(w);
  return s;
}

} // namespace

Status check_image_name(std::string_view name) {
  if (name.empty() || name.size() > 255)
    return Status::error("'" + shown(name) + "' is not a file name of 1 to 255 characters");
  if (name.front() == '.')
    return Status::error("'" + shown(name) + "' starts with a dot; accepted: a plain file name [A-Za-z0-9._-]+ "
                                              "not starting with '.'");
  for (char c : name)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
          c == '-'))
      return Status::error("'" + shown(name) + "' has a character outside [A-Za-z0-9._-] (a plain file name inside "
                                               "the screen directory is accepted)");
  return {};
}

Result<ScreenFile> parse_screen_file(std::string_view text) {
  if (text.size() > kMaxScreenFileBytes)
    return Status::error("the file has " + std::to_string(text.size()) + " bytes; at most " +
                         std::to_string(kMaxScreenFileBytes) + " are accepted");
  std::vector<std::string_view> lines;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos)
      end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r')
      line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  while (!lines.empty() && split_words(lines.back()).empty())
    lines.pop_back(); // trailing blank lines
  const char *fields[] = {"header", "version", "image", "homography"};
  if (lines.size() < 4)
    return line_error(int(lines.size()) + 1, fields[lines.size()],
                      "missing (the file has " + std::to_string(lines.size()) + " of its 4 lines)");
  if (lines.size() > 4)
    return line_error(5, "end", "unexpected '" + shown(lines[4]) + "' after the 4 lines of the format");

  ScreenFile file;
  const auto header = split_words(lines[0]);
  if (header.size() != 2 || header[0] != kMagic || header[1] != kFormatVersion)
    return line_error(1, "header", "'" + shown(lines[0]) + "' is not '" + std::string(kMagic) + " " +
                                       std::string(kFormatVersion) + "'");

  const auto version = split_words(lines[1]);
  if (version.empty() || version[0] != "version")
    return line_error(2, "version", "'" + shown(lines[1]) + "' does not start with 'version'");
  if (version.size() != 2)
    return line_error(2, "version", "'" + shown(join(version)) + "' is not 'version <unsigned integer>'");
  {
    const auto v = version[1];
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), file.version);
    if (ec != std::errc() || end != v.data() + v.size())
      return line_error(2, "version", "'" + shown(v) + "' is not an unsigned integer (0 to 2^64 - 1)");
  }

  const auto image = split_words(lines[2]);
  if (image.empty() || image[0] != "image")
    return line_error(3, "image", "'" + shown(lines[2]) + "' does not start with 'image'");
  if (image.size() != 2)
    return line_error(3, "image", "'" + shown(join(image)) + "' is not 'image <file name>'");
  if (Status st = check_image_name(image[1]); !st)
    return line_error(3, "image", st.message());
  file.image = std::string(image[1]);

  const auto h = split_words(lines[3]);
  if (h.empty() || h[0] != "homography")
    return line_error(4, "homography", "'" + shown(lines[3]) + "' does not start with 'homography'");
  if (h.size() != 10)
    return line_error(4, "homography", "has " + std::to_string(h.size() - 1) + " numbers; 9 (row-major) are accepted");
  for (std::size_t k = 0; k < 9; ++k) {
    const auto t = h[k + 1];
    double value = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(value))
      return line_error(4, "homography",
                        "element " + std::to_string(k + 1) + " '" + shown(t) + "' is not a finite number");
    file.homography.m[k] = value;
  }
  if (const double c = file.homography.conditioning(); !(c >= kMinHomographyConditioning)) {
    std::ostringstream s;
    s << "the matrix is singular (|det| / product of row norms = " << c << ", at least "
      << kMinHomographyConditioning << " is accepted)";
    return line_error(4, "homography", s.str());
  }
  return file;
}

Result<std::shared_ptr<const ScreenState>> load_screen_state(const std::string &dir, const ScreenFile &file) {
  if (Status st = check_image_name(file.image); !st)
    return Status::error("image: " + st.message());
  const std::string path = (std::filesystem::path(dir) / file.image).string();
  auto input = InputFile::open(path, "screen image");
  if (!input)
    return input.status();
  ImageLimits limits;
  limits.max_pixels = std::uint64_t(kMaxScreenSide) * kMaxScreenSide;
  auto header = check_image_fd(input->fd(), path, limits);
  if (!header)
    return header.status();
  if (header->width > std::uint64_t(kMaxScreenSide) || header->height > std::uint64_t(kMaxScreenSide))
    return Status::error("screen image '" + path + "' is " + std::to_string(header->width) + "x" +
                         std::to_string(header->height) + "; at most " + std::to_string(kMaxScreenSide) +
                         " pixels on a side are accepted");
  if (header->channels != 1)
    return Status::error("screen image '" + path + "' has " + std::to_string(header->channels) +
                         " channels; a grey (single-channel) image is accepted");
  if (header->bits_per_sample != 8 && header->bits_per_sample != 16)
    return Status::error("screen image '" + path + "' has " + std::to_string(header->bits_per_sample) +
                         " bits per sample; 8 or 16 are accepted");
  // OpenCV decodes the file that was checked, not whatever the path names by now.
  const std::string self = "/proc/self/fd/" + std::to_string(input->fd());
  std::error_code ec;
  cv::Mat m;
  try {
    m = cv::imread(std::filesystem::exists(self, ec) ? self : path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception &e) {
    return Status::error("screen image '" + path + "' could not be decoded: " + e.what());
  }
  if (m.empty())
    return Status::error("screen image '" + path + "' is not an image OpenCV can read (PNG or TIFF expected)");
  if (m.type() != CV_8UC1 && m.type() != CV_16UC1)
    return Status::error("screen image '" + path + "' decodes to " + std::to_string(m.channels()) + " channel(s) of " +
                         std::to_string(m.elemSize1() * 8) + " bits; a grey 8- or 16-bit image is accepted");

  auto state = std::make_shared<ScreenState>();
  state->version = file.version;
  state->image_name = file.image;
  state->to_sensor = file.homography;
  const auto inverse = file.homography.inverse();
  if (!inverse)
    return Status::error("homography: the matrix is singular");
  state->to_screen = *inverse;
  const double ws = m.cols, hs = m.rows;
  const double corner_w[] = {file.homography.w_at(0, 0), file.homography.w_at(ws, 0), file.homography.w_at(0, hs),
                             file.homography.w_at(ws, hs)};
  const bool positive = corner_w[0] > 0;
  for (double w : corner_w)
    if (!(w != 0 && (w > 0) == positive)) {
      std::ostringstream s;
      s << "homography: w = h31 u + h32 v + h33 changes sign over the " << m.cols << "x" << m.rows
        << " screen (corners: " << corner_w[0] << ", " << corner_w[1] << ", " << corner_w[2] << ", " << corner_w[3]
        << "): part of the screen would be at or behind the horizon";
      return Status::error(s.str());
    }
  state->front_sign = positive ? 1.0 : -1.0;
  state->image.resize(m.cols, m.rows);
  const double scale = m.depth() == CV_8U ? 1.0 / 255.0 : 1.0 / 65535.0;
  for (int y = 0; y < m.rows; ++y) {
    float *out = state->image.row(y);
    if (m.depth() == CV_8U) {
      const auto *src = m.ptr<std::uint8_t>(y);
      for (int x = 0; x < m.cols; ++x)
        out[x] = float(src[x] * scale);
    } else {
      const auto *src = m.ptr<std::uint16_t>(y);
      for (int x = 0; x < m.cols; ++x)
        out[x] = float(src[x] * scale);
    }
  }
  return std::shared_ptr<const ScreenState>(std::move(state));
}

std::string shown_file_text(std::uint64_t version, std::uint64_t frame_id) {
  return "polard-lcd-shown 1\nversion " + std::to_string(version) + "\nframe_id " + std::to_string(frame_id) + "\n";
}

Status write_shown_file(const std::string &dir, std::uint64_t version, std::uint64_t frame_id) {
  const std::filesystem::path final_path = std::filesystem::path(dir) / kShownFileName;
  const std::filesystem::path tmp = final_path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << shown_file_text(version, frame_id);
    out.flush();
    if (!out)
      return Status::error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, final_path, ec);
  if (ec)
    return Status::error("cannot rename " + tmp.string() + " to " + final_path.string() + ": " + ec.message());
  return {};
}

} // namespace polar::scene
