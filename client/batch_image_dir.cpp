// A directory of raw mosaic image files as a batch source (client/batch_image_dir.h).
#include "batch_image_dir.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "core/input_file.h"
#include "core/mosaic_io.h"
#include "polar/v1/frame.pb.h"

namespace polarctl {
namespace {

namespace fs = std::filesystem;
using polar::Status;

// meta.json is a few kB (the FrameHeader); more is not a recorded frame's.
constexpr std::uint64_t kMaxMetaBytes = 1 << 20;

struct DirFrame {
  std::string path; // the image file
  std::string name; // frame directory or file stem
  polar::recording::FrameRecord record;
  int bits = 0;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

bool is_frame_dir_name(const std::string &name) {
  return name.size() > 5 && name.compare(0, 5, "frame") == 0 &&
         std::all_of(name.begin() + 5, name.end(), [](unsigned char c) { return std::isdigit(c); });
}

// bits, phase and the FrameHeader of a recorded frame (client/recorded_frame.h wrote it).
Status read_meta(const std::string &path, DirFrame &frame, polar::v1::FrameHeader &header) {
  auto file = polar::InputFile::open(path, "recorded frame metadata");
  if (!file.ok())
    return file.status();
  auto bytes = file->read_all(kMaxMetaBytes);
  if (!bytes.ok())
    return bytes.status();
  google::protobuf::Struct meta;
  const std::string text(bytes->begin(), bytes->end());
  if (!google::protobuf::util::JsonStringToMessage(text, &meta).ok())
    return Status::error(path + ": not a JSON object");
  const auto &fields = meta.fields();
  const auto bits = fields.find("bits");
  if (bits == fields.end() || !bits->second.has_number_value())
    return Status::error(path + ": \"bits\" is missing or not a number");
  const double b = bits->second.number_value();
  if (!(b == 8 || b == 10 || b == 12 || b == 16))
    return Status::error(path + ": \"bits\" " + std::to_string(b) + " is not 8, 10, 12 or 16");
  frame.bits = int(b);
  const auto phase = fields.find("phase");
  if (phase == fields.end() || !phase->second.has_string_value())
    return Status::error(path + ": \"phase\" is missing or not a string (\"dx,dy\")");
  auto parsed = polar::MosaicPhase::parse(phase->second.string_value());
  if (!parsed.ok())
    return Status::error(path + ": \"phase\": " + parsed.message());
  frame.record.phase = *parsed;
  if (const auto h = fields.find("header"); h != fields.end() && h->second.has_struct_value()) {
    std::string json;
    google::protobuf::util::JsonParseOptions o;
    o.ignore_unknown_fields = true;
    if (!google::protobuf::util::MessageToJsonString(h->second.struct_value(), &json).ok() ||
        !google::protobuf::util::JsonStringToMessage(json, &header, o).ok())
      return Status::error(path + ": \"header\" is not a FrameHeader");
    auto &r = frame.record;
    r.frame_id = header.frame_id();
    r.sequence = header.sequence();
    r.timestamp_ns = header.timestamp_ns();
    r.host_timestamp_ns = header.host_timestamp_ns();
    r.exposure_us = header.exposure_us();
    r.gain_db = header.gain_db();
  }
  return Status();
}

class ImageDirSource final : public BatchSource {
public:
  ImageDirSource(std::vector<DirFrame> frames, polar::recording::RecordingInfo info, polar::ImageLimits limits)
      : frames_(std::move(frames)), info_(std::move(info)), limits_(std::move(limits)) {}
  const polar::recording::RecordingInfo &info() const override { return info_; }
  std::uint64_t frames() const override { return frames_.size(); }
  std::vector<polar::recording::LossRecord> losses() const override { return {}; }
  std::string frame_name(std::uint64_t index) const override { return frames_[index].name; }
  Status read(std::uint64_t index, BatchFrame &out) const override {
    const DirFrame &f = frames_[index];
    polar::MosaicFileOptions o;
    o.bits = f.bits == 8 ? 0 : f.bits; // an 8-bit file's full scale is its own
    o.limits = limits_;
    auto mosaic = polar::read_mosaic_file(f.path, o);
    if (!mosaic.ok())
      return mosaic.status();
    if (mosaic->width() != info_.width || mosaic->height() != info_.height)
      return Status::error(f.path + ": " + std::to_string(mosaic->width()) + "x" + std::to_string(mosaic->height()) +
                           " differs from the first file's " + std::to_string(info_.width) + "x" +
                           std::to_string(info_.height));
    // The decoder normalised code / (2^bits - 1); rounding back is exact for <= 16 bits.
    const float full = float((1u << f.bits) - 1u);
    out.codes.resize(mosaic->size());
    const float *v = mosaic->data();
    for (std::size_t i = 0; i < out.codes.size(); ++i)
      out.codes[i] = std::uint16_t(std::clamp(std::nearbyint(v[i] * full), 0.0f, full));
    out.record = f.record;
    return Status();
  }

private:
  std::vector<DirFrame> frames_;
  polar::recording::RecordingInfo info_;
  polar::ImageLimits limits_;
};

} // namespace

polar::Result<std::unique_ptr<BatchSource>> open_image_dir_source(const std::string &dir,
                                                                  const BatchSourceOptions &options) {
  std::vector<DirFrame> frames;
  std::vector<std::string> recorded, plain;
  std::error_code ec;
  for (const auto &entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    std::error_code e2;
    if (entry.is_directory(e2) && is_frame_dir_name(name) && fs::is_regular_file(entry.path() / "mosaic.png", e2))
      recorded.push_back(name);
    else if (entry.is_regular_file(e2)) {
      const std::string ext = lower(entry.path().extension().string());
      if (ext == ".png" || ext == ".tif" || ext == ".tiff")
        plain.push_back(name);
    }
  }
  if (ec)
    return Status::error("--input '" + dir + "': cannot list the directory: " + ec.message());
  const bool layout = !recorded.empty();
  auto &names = layout ? recorded : plain;
  std::sort(names.begin(), names.end());
  if (names.empty())
    return Status::error("--input '" + dir +
                         "': no frameNNNNNN/mosaic.png entries (polarctl record's layout) and no *.png, *.tif, "
                         "*.tiff files");

  polar::recording::RecordingInfo info;
  info.source = layout ? "polarctl record (recorded-frame directory)" : "image files";
  int file_bits = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    DirFrame f;
    f.name = layout ? names[i] : fs::path(names[i]).stem().string();
    f.path = (layout ? fs::path(dir) / names[i] / "mosaic.png" : fs::path(dir) / names[i]).string();
    f.record.frame_id = f.record.sequence = i + 1;
    f.record.phase = options.phase;
    auto header = polar::check_image_file(f.path, options.limits);
    if (!header.ok())
      return header.status();
    if (header->channels != 1)
      return Status::error(f.path + ": " + std::to_string(header->channels) + " channels; a raw mosaic has one");
    if (i == 0) {
      info.width = int(header->width);
      info.height = int(header->height);
      file_bits = header->bits_per_sample;
    } else if (int(header->width) != info.width || int(header->height) != info.height ||
               header->bits_per_sample != file_bits) {
      return Status::error(f.path + ": " + std::to_string(header->width) + "x" + std::to_string(header->height) + ", " +
                           std::to_string(header->bits_per_sample) + " bits differs from " + frames[0].path + " (" +
                           std::to_string(info.width) + "x" + std::to_string(info.height) + ", " +
                           std::to_string(file_bits) + " bits): one batch is one size and depth");
    }
    if (layout) {
      polar::v1::FrameHeader h;
      if (auto s = read_meta((fs::path(dir) / names[i] / "meta.json").string(), f, h); !s.ok())
        return s;
      if (i == 0) {
        info.camera_serial = h.camera_serial();
        info.camera_vendor = h.camera_vendor();
        info.camera_model = h.camera_model();
        info.pixel_format = h.pixel_format();
      }
    } else if (file_bits == 8) {
      f.bits = 8;
    } else if (file_bits == 16) {
      f.bits = options.bits > 0 ? options.bits : 16;
    } else if (options.bits > 0) {
      f.bits = options.bits; // float files: quantised to --bits codes
    } else {
      return Status::error(f.path + ": a " + std::to_string(file_bits) +
                           "-bit file has no sensor codes: --bits N says which codes to store it as");
    }
    if (i > 0 && f.bits != frames[0].bits)
      return Status::error(f.path + ": " + std::to_string(f.bits) + " pixel bits differ from " + frames[0].path +
                           "'s " + std::to_string(frames[0].bits));
    frames.push_back(std::move(f));
  }
  info.pixel_bits = frames[0].bits;
  if (info.pixel_format.empty())
    info.pixel_format = "Mono" + std::to_string(info.pixel_bits);
  return std::unique_ptr<BatchSource>(std::make_unique<ImageDirSource>(std::move(frames), std::move(info), options.limits));
}

} // namespace polarctl
