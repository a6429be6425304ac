// The recording source of polarctl demosaic's batch mode and the choice between a recording
// and a directory of image files (client/batch_source.h; the directory: batch_image_dir.cpp).
#include "batch_source.h"

#include <cstdio>
#include <filesystem>

#include "batch_hdf5_guard.h"
#include "batch_image_dir.h"

namespace polarctl {
namespace {

using polar::recording::RecordingReader;

class RecordingSource final : public BatchSource {
public:
  RecordingSource(std::string path, std::unique_ptr<RecordingReader> reader)
      : path_(std::move(path)), reader_(std::move(reader)), info_(reader_->info()) {
    info_.planes.clear(); // the input's own planes are not carried over; the output has its own
  }
  const polar::recording::RecordingInfo &info() const override { return info_; }
  std::uint64_t frames() const override { return reader_->frames(); }
  std::vector<polar::recording::LossRecord> losses() const override { return reader_->losses(); }
  std::string frame_name(std::uint64_t index) const override {
    char name[32];
    std::snprintf(name, sizeof name, "frame%06llu", static_cast<unsigned long long>(index + 1));
    return name;
  }
  polar::Status read(std::uint64_t index, BatchFrame &frame) const override {
    const auto guard = batch_hdf5_guard();
    auto record = reader_->record(index);
    if (!record.ok())
      return polar::Status::error(path_ + ": frame " + std::to_string(index) + ": " + record.message());
    frame.record = *record;
    if (auto s = reader_->read_codes(index, frame.codes); !s.ok())
      return polar::Status::error(path_ + ": frame " + std::to_string(index) + ": " + s.message());
    return polar::Status();
  }

private:
  std::string path_;
  std::unique_ptr<RecordingReader> reader_;
  polar::recording::RecordingInfo info_;
};

bool ends_with(const std::string &s, const std::string &suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

} // namespace

bool is_recording_path(const std::string &path) { return ends_with(path, ".h5") || ends_with(path, ".hdf5"); }

polar::Result<std::unique_ptr<BatchSource>> open_batch_source(const std::string &path,
                                                              const BatchSourceOptions &options) {
  std::error_code ec;
  if (is_recording_path(path)) {
    if (!std::filesystem::is_regular_file(path, ec))
      return polar::Status::error("--input '" + path + "': no such recording file");
    auto reader = RecordingReader::open(path);
    if (!reader.ok())
      return polar::Status::error("--input '" + path + "': " + reader.message());
    if ((*reader)->frames() == 0)
      return polar::Status::error("--input '" + path + "': the recording has no complete frame");
    return std::unique_ptr<BatchSource>(std::make_unique<RecordingSource>(path, std::move(*reader)));
  }
  if (std::filesystem::is_directory(path, ec))
    return open_image_dir_source(path, options);
  return polar::Status::error("--input '" + path +
                              "': batch mode (--output) reads a recording (*.h5, *.hdf5) or a directory of "
                              "PNG/TIFF mosaics; for one image file use --output-dir");
}

} // namespace polarctl
