// The output sinks of polarctl demosaic's batch mode (client/batch_sink.h): a recording
// (RecordingWriter, create or resume) and a directory of per-frame TIFF (and PNG) planes.
#include <algorithm>
#include <filesystem>
#include <span>

#include "batch_hdf5_guard.h"
#include "batch_sink.h"
#include "core/mosaic_io.h"
#include "core/staged_files.h"

namespace polarctl {
namespace {

namespace fs = std::filesystem;
using polar::Status;
using polar::recording::RecordingInfo;
using polar::recording::RecordingReader;
using polar::recording::RecordingWriter;

// A directory output's file for a plane: the one-file mode's names (s0 is intensity.tiff, the
// validity bits an 8-bit PNG).
std::string plane_file(const std::string &plane) {
  if (plane == "validity")
    return "validity.png";
  return (plane == "s0" ? "intensity" : plane) + ".tiff";
}

std::string overwrite_hint(const std::string &path) {
  return "; --overwrite starts '" + path + "' over";
}

class RecordingSink final : public BatchSink {
public:
  RecordingSink(std::unique_ptr<RecordingWriter> writer, std::vector<std::string> planes, std::uint64_t done,
                bool complete)
      : writer_(std::move(writer)), planes_(std::move(planes)), done_(done), complete_(complete) {}
  std::uint64_t frames_done() const override { return done_; }
  bool complete() const override { return complete_; }
  Status write(std::uint64_t, const BatchFrame &frame, const polar::PolarPlanes &planes) override {
    spans_.clear();
    for (const auto &name : planes_) {
      if (name != "validity") {
        spans_.push_back(batch_plane(planes, name).span());
        continue;
      }
      // The writer takes every plane as floats and stores this one as uint8 (is_u8_plane):
      // the bits 0..7 pass through a float exactly.
      validity_values_.assign(planes.validity.data(), planes.validity.data() + planes.validity.size());
      spans_.push_back(validity_values_);
    }
    const auto guard = batch_hdf5_guard();
    return writer_->append(frame.record, frame.codes, spans_);
  }
  Status finish(bool complete) override {
    if (!writer_)
      return Status();
    const auto guard = batch_hdf5_guard();
    auto s = writer_->close(complete);
    writer_.reset();
    return s;
  }

private:
  std::unique_ptr<RecordingWriter> writer_; // null when an earlier run completed the file
  std::vector<std::string> planes_;          // RecordingInfo.planes, in its order
  std::vector<std::span<const float>> spans_;
  std::vector<float> validity_values_;
  std::uint64_t done_ = 0;
  bool complete_ = false;
};

polar::Result<std::unique_ptr<BatchSink>> open_recording_sink(const std::string &path, const BatchSource &source,
                                                              const BatchSinkOptions &options) {
  RecordingInfo info = source.info();
  info.source = "polarctl demosaic";
  info.created_utc.clear();
  info.config = options.settings_text;
  info.compression = options.compression;
  info.planes = options.planes;
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  if (exists && options.overwrite && !fs::remove(path, ec))
    return Status::error("--output '" + path + "': cannot remove it for --overwrite: " + ec.message());
  if (!exists || options.overwrite) {
    auto writer = RecordingWriter::create(path, info);
    if (!writer.ok())
      return Status::error("--output '" + path + "': " + writer.message());
    // The input's losses stay on record: the output is the same recording, reprocessed.
    for (const auto &loss : source.losses())
      if (auto s = (*writer)->add_loss(loss); !s.ok())
        return Status::error("--output '" + path + "': " + s.message());
    return std::unique_ptr<BatchSink>(std::make_unique<RecordingSink>(std::move(*writer), options.planes, 0, false));
  }
  // Resume: the same settings and input, or nothing (a file of mixed settings would look
  // like one run's).
  std::uint64_t done = 0;
  {
    auto existing = RecordingReader::open(path);
    if (!existing.ok())
      return Status::error("--output '" + path + "' exists and cannot be resumed: " + existing.message() +
                           overwrite_hint(path));
    const RecordingInfo &old = (*existing)->info();
    if (old.config != info.config)
      return Status::error("--output '" + path +
                           "' was made with other settings or from another input (its config attribute differs: "
                           "method, model, precision, tile, planes, confidence or input)" +
                           overwrite_hint(path));
    if (old.width != info.width || old.height != info.height || old.pixel_bits != info.pixel_bits)
      return Status::error("--output '" + path + "' holds " + std::to_string(old.width) + "x" +
                           std::to_string(old.height) + " " + std::to_string(old.pixel_bits) +
                           "-bit frames, the input " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                           " " + std::to_string(info.pixel_bits) + "-bit" + overwrite_hint(path));
    done = (*existing)->frames();
    if (done > source.frames())
      return Status::error("--output '" + path + "' has " + std::to_string(done) + " frames, the input only " +
                           std::to_string(source.frames()) + overwrite_hint(path));
    if ((*existing)->complete())
      return std::unique_ptr<BatchSink>(std::make_unique<RecordingSink>(nullptr, options.planes, done, true));
    info.created_utc = old.created_utc;
    info.compression = old.compression; // the file's filters are fixed at creation
  }
  auto writer = RecordingWriter::resume(path, info);
  if (!writer.ok())
    return Status::error("--output '" + path + "' cannot be resumed: " + writer.message() + overwrite_hint(path));
  done = (*writer)->frames();
  return std::unique_ptr<BatchSink>(std::make_unique<RecordingSink>(std::move(*writer), options.planes, done, false));
}

// OUT/<frame name>/intensity.tiff, aolp.tiff, dolp.tiff (or the --planes), each frame's
// files staged together (core/staged_files.h), so a frame directory with all of them is a
// finished frame.
class DirectorySink final : public BatchSink {
public:
  DirectorySink(std::string dir, const BatchSource &source, std::vector<std::string> planes, std::uint64_t done)
      : dir_(std::move(dir)), source_(source), planes_(std::move(planes)), done_(done) {}
  std::uint64_t frames_done() const override { return done_; }
  bool complete() const override { return done_ == source_.frames(); }
  Status write(std::uint64_t index, const BatchFrame &, const polar::PolarPlanes &planes) override {
    const std::string frame_dir = dir_ + "/" + source_.frame_name(index);
    std::error_code ec;
    fs::create_directories(frame_dir, ec);
    if (ec)
      return Status::error("cannot create '" + frame_dir + "': " + ec.message());
    polar::StagedFiles staged(frame_dir);
    for (const auto &plane : planes_) {
      const std::string name = plane_file(plane);
      auto bytes = plane == "validity" ? polar::encode_u8_png(planes.validity)
                                       : polar::encode_float_tiff(batch_plane(planes, plane));
      if (!bytes.ok())
        return Status::error("could not write '" + frame_dir + "/" + name + "': " + bytes.message());
      if (auto s = staged.add(name, *bytes); !s.ok())
        return s;
    }
    return staged.commit();
  }
  Status finish(bool) override { return Status(); }

private:
  std::string dir_;
  const BatchSource &source_;
  std::vector<std::string> planes_;
  std::uint64_t done_ = 0;
};

} // namespace

polar::Result<std::vector<std::string>> parse_batch_planes(const std::string &text) {
  std::vector<std::string> planes;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string name = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (name != "s0" && name != "s1" && name != "s2" && name != "aolp" && name != "dolp" && !is_confidence_plane(name))
      return Status::error("--planes '" + text + "': '" + name + "' is not a plane; accepted: " + kBatchPlaneNames +
                           ", comma-separated");
    if (std::find(planes.begin(), planes.end(), name) != planes.end())
      return Status::error("--planes '" + text + "': '" + name + "' is named twice");
    planes.push_back(name);
    if (comma == std::string::npos)
      return planes;
    start = comma + 1;
  }
}

bool is_confidence_plane(const std::string &name) { return name == "validity" || name == "aolp_sigma"; }

const polar::ImageF &batch_plane(const polar::PolarPlanes &planes, const std::string &name) {
  if (name == "s1")
    return planes.s1;
  if (name == "s2")
    return planes.s2;
  if (name == "aolp")
    return planes.aolp;
  if (name == "dolp")
    return planes.dolp;
  if (name == "aolp_sigma")
    return planes.aolp_sigma;
  return planes.s0;
}

std::string batch_settings_text(const std::string &input, const std::string &method, const std::string &model,
                                const std::string &precision, int tile, const std::string &input_config,
                                const std::vector<std::string> &planes, const std::string &confidence) {
  std::string text = "[polarctl demosaic]\ninput = " + input + "\nmethod = " + method + "\n";
  if (!model.empty())
    text += "model = " + model + "\nprecision = " + precision + "\ntile = " + std::to_string(tile) + "\n";
  text += "planes =";
  for (const auto &p : planes)
    text += " " + p;
  text += "\n" + confidence;
  if (!input_config.empty())
    text += "[input config]\n" + input_config;
  return text;
}

polar::Result<std::unique_ptr<BatchSink>> open_batch_sink(const std::string &path, const BatchSource &source,
                                                          const BatchSinkOptions &options) {
  if (is_recording_path(path))
    return open_recording_sink(path, source, options);
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_directory(path, ec))
    return Status::error("--output '" + path + "' is neither a recording (*.h5, *.hdf5) nor a directory");
  if (options.overwrite)
    for (std::uint64_t i = 0; i < source.frames(); ++i)
      fs::remove_all(fs::path(path) / source.frame_name(i), ec);
  fs::create_directories(path, ec);
  if (ec)
    return Status::error("cannot create --output directory '" + path + "': " + ec.message());
  std::uint64_t done = 0;
  const auto finished = [&](std::uint64_t index) {
    const fs::path frame = fs::path(path) / source.frame_name(index);
    return std::all_of(options.planes.begin(), options.planes.end(),
                       [&](const std::string &plane) { return fs::exists(frame / plane_file(plane), ec); });
  };
  while (done < source.frames() && finished(done))
    ++done;
  return std::unique_ptr<BatchSink>(std::make_unique<DirectorySink>(path, source, options.planes, done));
}

} // namespace polarctl
