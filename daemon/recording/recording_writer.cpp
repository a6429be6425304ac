// RecordingWriter: appends frames to a version 1 recording (layout: docs/recording.md).
#include <algorithm>
#include <array>
#include <filesystem>

#include "recording/hdf5_handle.h"
#include "recording/recording_file.h"
#include "recording/recording_layout.h"

namespace polar::recording {

using layout::FrameRow;
using layout::LossRow;

struct RecordingWriter::Impl {
  std::string path;
  RecordingInfo info;
  Hdf5Handle file, mosaic, frames, losses;
  std::vector<Hdf5Handle> planes;
  Hdf5Handle frame_memory = layout::frame_type(false);
  Hdf5Handle loss_memory = layout::loss_type(false);
  std::uint64_t frames_written = 0, losses_written = 0, lost = 0;
  std::uint16_t max_code = 0;
  bool closed = false;

  Status fail(const std::string &what) const { return Status::error("recording " + path + ": " + what); }

  // The frame's pixels (write_mosaic(dataset, index), then the planes), a flush, its /frames
  // row, a flush: a kill at any point leaves the frames before it complete.
  Status check_frame(const FrameRecord &record, std::span<const std::span<const float>> planes) const;
  template <typename WriteMosaic>
  Status write_frame(const FrameRecord &record, std::span<const std::span<const float>> frame_planes,
                     WriteMosaic write_mosaic);
};

namespace {

// The default (earliest) file format, not SWMR: a killed writer's file opens in h5py and any
// HDF5 1.8+ tool without h5clear. Locking is kept for the writer (two writers would corrupt
// the file) but ignored where the file system has none.
Hdf5Handle file_access() {
  Hdf5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_file_locking(fapl.get(), true, true);
  return fapl;
}

// A chunked, extendible dataset of [0, dims...] rows, one row per chunk (frames) or `rows` per chunk.
Result<Hdf5Handle> create_dataset(hid_t parent, const char *name, hid_t type, std::span<const hsize_t> row,
                                  hsize_t rows_per_chunk, const Compression &compression) {
  std::vector<hsize_t> dims{0}, max{H5S_UNLIMITED}, chunk{rows_per_chunk};
  dims.insert(dims.end(), row.begin(), row.end());
  max.insert(max.end(), row.begin(), row.end());
  chunk.insert(chunk.end(), row.begin(), row.end());
  Hdf5Handle space(H5Screate_simple(int(dims.size()), dims.data(), max.data()), H5Sclose);
  Hdf5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(dcpl.get(), int(chunk.size()), chunk.data());
  // Chunks are written when they fill: no fill values are written first.
  H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER);
  if (compression.kind != Compression::Kind::None) {
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
      return Status::error("compression " + compression.name() + ": this HDF5 library has no deflate filter");
    if (compression.kind == Compression::Kind::ShuffleDeflate)
      H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), unsigned(compression.level));
  }
  Hdf5Handle ds(H5Dcreate2(parent, name, type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok())
    return Status::error(std::string("cannot create the dataset '") + name + "'");
  return ds;
}

// Writes `data` as row `index` of a dataset of rows of `row` elements, growing it by one.
bool append_row(hid_t dataset, hid_t memory_type, std::uint64_t index, std::span<const hsize_t> row,
                const void *data) {
  std::vector<hsize_t> dims{index + 1}, start{index}, count{1};
  dims.insert(dims.end(), row.begin(), row.end());
  start.resize(dims.size(), 0);
  count.insert(count.end(), row.begin(), row.end());
  if (H5Dset_extent(dataset, dims.data()) < 0)
    return false;
  Hdf5Handle file_space(H5Dget_space(dataset), H5Sclose);
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0)
    return false;
  Hdf5Handle memory_space(H5Screate_simple(int(count.size()), count.data(), nullptr), H5Sclose);
  return H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, data) >= 0;
}

Status check_same(const RecordingInfo &file, const RecordingInfo &want) {
  auto differs = [](const char *field, const std::string &in_file, const std::string &given) {
    return Status::error(std::string(field) + " differs: the file has '" + in_file + "', given '" + given + "'");
  };
  const std::pair<const char *, std::pair<const std::string *, const std::string *>> strings[] = {
      {"camera_serial", {&file.camera_serial, &want.camera_serial}},
      {"camera_vendor", {&file.camera_vendor, &want.camera_vendor}},
      {"camera_model", {&file.camera_model, &want.camera_model}},
      {"pixel_format", {&file.pixel_format, &want.pixel_format}},
      {"config", {&file.config, &want.config}}};
  for (const auto &[field, values] : strings)
    if (*values.first != *values.second)
      return differs(field, *values.first, *values.second);
  if (file.pixel_bits != want.pixel_bits)
    return differs("pixel_bits", std::to_string(file.pixel_bits), std::to_string(want.pixel_bits));
  if (file.width != want.width || file.height != want.height)
    return differs("size", std::to_string(file.width) + "x" + std::to_string(file.height),
                   std::to_string(want.width) + "x" + std::to_string(want.height));
  if (file.compression.name() != want.compression.name())
    return differs("compression", file.compression.name(), want.compression.name());
  if (file.planes != want.planes)
    return differs("planes", layout::join_planes(file.planes), layout::join_planes(want.planes));
  return {};
}

} // namespace

template <typename WriteMosaic>
Status RecordingWriter::Impl::write_frame(const FrameRecord &record, std::span<const std::span<const float>> frame_planes,
                                          WriteMosaic write_mosaic) {
  QuietHdf5Errors quiet;
  const std::array<hsize_t, 2> image{hsize_t(info.height), hsize_t(info.width)};
  const std::uint64_t index = frames_written;
  if (!write_mosaic(mosaic.get(), index))
    return fail("cannot write /mosaic frame " + std::to_string(index) + " (disk full?)");
  for (std::size_t p = 0; p < frame_planes.size(); ++p)
    if (!append_row(planes[p].get(), H5T_NATIVE_FLOAT, index, image, frame_planes[p].data()))
      return fail("cannot write /planes/" + info.planes[p] + " frame " + std::to_string(index) + " (disk full?)");
  // The pixels reach the file before the row that makes the frame complete (crash safety).
  if (H5Fflush(file.get(), H5F_SCOPE_LOCAL) < 0)
    return fail("cannot flush frame " + std::to_string(index) + " (disk full?)");
  const FrameRow row = layout::to_row(record);
  if (!append_row(frames.get(), frame_memory.get(), index, {}, &row))
    return fail("cannot write /frames row " + std::to_string(index) + " (disk full?)");
  if (H5Fflush(file.get(), H5F_SCOPE_LOCAL) < 0)
    return fail("cannot flush frame " + std::to_string(index) + " (disk full?)");
  frames_written = index + 1;
  return {};
}

RecordingWriter::RecordingWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

RecordingWriter::~RecordingWriter() {
  if (impl_ && !impl_->closed) {
    QuietHdf5Errors quiet;
    H5Fflush(impl_->file.get(), H5F_SCOPE_LOCAL);
  }
}

Result<std::unique_ptr<RecordingWriter>> RecordingWriter::create(const std::string &path, const RecordingInfo &info) {
  if (Status s = layout::validate_info(info); !s)
    return Status::error("recording " + path + ": " + s.message());
  std::error_code ec;
  if (std::filesystem::exists(path, ec))
    return Status::error("recording " + path + " already exists (a recording is never overwritten)");
  QuietHdf5Errors quiet;
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->info = info;
  impl->max_code = std::uint16_t((1u << info.pixel_bits) - 1);
  Hdf5Handle fapl = file_access();
  impl->file = Hdf5Handle(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get()), H5Fclose);
  if (!impl->file.ok())
    return impl->fail("cannot be created (directory missing or not writable?)");
  if (Status s = layout::write_info(impl->file.get(), info); !s)
    return impl->fail(s.message());

  const std::array<hsize_t, 2> image{hsize_t(info.height), hsize_t(info.width)};
  auto mosaic = create_dataset(impl->file.get(), layout::kMosaic, H5T_STD_U16LE, image, 1, info.compression);
  if (!mosaic)
    return impl->fail(mosaic.message());
  impl->mosaic = std::move(*mosaic);
  Hdf5Handle frame_file_type = layout::frame_type(true);
  auto frames = create_dataset(impl->file.get(), layout::kFrames, frame_file_type.get(), {}, 256, Compression{});
  if (!frames)
    return impl->fail(frames.message());
  impl->frames = std::move(*frames);
  Hdf5Handle loss_file_type = layout::loss_type(true);
  auto losses = create_dataset(impl->file.get(), layout::kLosses, loss_file_type.get(), {}, 64, Compression{});
  if (!losses)
    return impl->fail(losses.message());
  impl->losses = std::move(*losses);

  if (!info.planes.empty()) {
    Hdf5Handle group(H5Gcreate2(impl->file.get(), layout::kPlanes, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!group.ok())
      return impl->fail("cannot create the group /planes");
    for (const std::string &name : info.planes) {
      auto plane = create_dataset(group.get(), name.c_str(), is_u8_plane(name) ? H5T_STD_U8LE : H5T_IEEE_F32LE, image,
                                  1, info.compression);
      if (!plane)
        return impl->fail(plane.message());
      impl->planes.push_back(std::move(*plane));
    }
  }
  if (H5Fflush(impl->file.get(), H5F_SCOPE_LOCAL) < 0)
    return impl->fail("cannot be flushed");
  return std::unique_ptr<RecordingWriter>(new RecordingWriter(std::move(impl)));
}

Result<std::unique_ptr<RecordingWriter>> RecordingWriter::resume(const std::string &path, const RecordingInfo &info) {
  if (Status s = layout::validate_info(info); !s)
    return Status::error("recording " + path + ": " + s.message());
  // The reader's checks first: a hostile or foreign file is refused before it is opened for writing.
  auto reader = RecordingReader::open(path);
  if (!reader)
    return Status::error("cannot resume: " + reader.message());
  if ((*reader)->complete())
    return Status::error("recording " + path + " is complete; it cannot be resumed (start a new one)");
  if (Status s = check_same((*reader)->info(), info); !s)
    return Status::error("cannot resume recording " + path + ": " + s.message());
  const std::uint64_t complete_frames = (*reader)->frames();
  const std::uint64_t lost = (*reader)->frames_lost();
  const std::uint64_t loss_rows = (*reader)->losses().size();
  const RecordingInfo file_info = (*reader)->info();
  reader->reset();

  QuietHdf5Errors quiet;
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->info = file_info;
  impl->max_code = std::uint16_t((1u << info.pixel_bits) - 1);
  Hdf5Handle fapl = file_access();
  impl->file = Hdf5Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get()), H5Fclose);
  if (!impl->file.ok())
    return impl->fail("cannot be opened for writing (in use by another writer, or read-only?)");
  impl->mosaic = Hdf5Handle(H5Dopen2(impl->file.get(), layout::kMosaic, H5P_DEFAULT), H5Dclose);
  impl->frames = Hdf5Handle(H5Dopen2(impl->file.get(), layout::kFrames, H5P_DEFAULT), H5Dclose);
  impl->losses = Hdf5Handle(H5Dopen2(impl->file.get(), layout::kLosses, H5P_DEFAULT), H5Dclose);
  if (!impl->mosaic.ok() || !impl->frames.ok() || !impl->losses.ok())
    return impl->fail("cannot open /mosaic, /frames and /losses for writing");
  for (const std::string &name : file_info.planes) {
    const std::string dataset = std::string(layout::kPlanes) + "/" + name;
    impl->planes.emplace_back(H5Dopen2(impl->file.get(), dataset.c_str(), H5P_DEFAULT), H5Dclose);
    if (!impl->planes.back().ok())
      return impl->fail("cannot open /" + dataset + " for writing");
  }
  // Cut every frame dataset back to the complete frames: a partial frame is written again.
  // (H5Dset_extent reads as many dims as the dataset has: 3 for images, 1 for /frames.)
  const std::array<hsize_t, 3> dims{complete_frames, hsize_t(file_info.height), hsize_t(file_info.width)};
  bool ok = H5Dset_extent(impl->mosaic.get(), dims.data()) >= 0 && H5Dset_extent(impl->frames.get(), dims.data()) >= 0;
  for (const Hdf5Handle &plane : impl->planes)
    ok = ok && H5Dset_extent(plane.get(), dims.data()) >= 0;
  std::array<hsize_t, 1> loss_dims{loss_rows};
  ok = ok && H5Dset_extent(impl->losses.get(), loss_dims.data()) >= 0;
  if (!ok || H5Fflush(impl->file.get(), H5F_SCOPE_LOCAL) < 0)
    return impl->fail("cannot cut the datasets back to the " + std::to_string(complete_frames) + " complete frames");
  impl->frames_written = complete_frames;
  impl->losses_written = loss_rows;
  impl->lost = lost;
  return std::unique_ptr<RecordingWriter>(new RecordingWriter(std::move(impl)));
}

// What append() and append_chunk() check alike: open, and planes of the recording's size.
Status RecordingWriter::Impl::check_frame(const FrameRecord &record, std::span<const std::span<const float>> planes) const {
  const Impl &m = *this;
  if (m.closed)
    return m.fail("is closed; no frame can be appended");
  const std::size_t pixels = std::size_t(m.info.width) * std::size_t(m.info.height);
  if (planes.size() != m.info.planes.size())
    return m.fail("frame " + std::to_string(record.sequence) + " has " + std::to_string(planes.size()) +
                  " planes; the recording has " + std::to_string(m.info.planes.size()) + " (" +
                  layout::join_planes(m.info.planes) + ")");
  for (std::size_t p = 0; p < planes.size(); ++p)
    if (planes[p].size() != pixels)
      return m.fail("plane " + m.info.planes[p] + " of frame " + std::to_string(record.sequence) + " has " +
                    std::to_string(planes[p].size()) + " values, needs " + std::to_string(pixels));
  return {};
}

Status RecordingWriter::append(const FrameRecord &record, std::span<const std::uint16_t> codes,
                               std::span<const std::span<const float>> planes) {
  Impl &m = *impl_;
  if (Status s = m.check_frame(record, planes); !s)
    return s;
  const std::size_t pixels = std::size_t(m.info.width) * std::size_t(m.info.height);
  if (codes.size() != pixels)
    return m.fail("frame " + std::to_string(record.sequence) + " has " + std::to_string(codes.size()) +
                  " codes; the recording's " + std::to_string(m.info.width) + "x" + std::to_string(m.info.height) +
                  " needs " + std::to_string(pixels));
  // A code outside the format's range would be silent corruption of the file: refuse it.
  if (const auto top = std::max_element(codes.begin(), codes.end()); top != codes.end() && *top > m.max_code)
    return m.fail("frame " + std::to_string(record.sequence) + " has code " + std::to_string(*top) + " above " +
                  std::to_string(m.max_code) + " (pixel_bits " + std::to_string(m.info.pixel_bits) + ")");
  return m.write_frame(record, planes, [&](hid_t mosaic, std::uint64_t index) {
    const std::array<hsize_t, 2> image{hsize_t(m.info.height), hsize_t(m.info.width)};
    return append_row(mosaic, H5T_NATIVE_UINT16, index, image, codes.data());
  });
}

Status RecordingWriter::append_chunk(const FrameRecord &record, std::span<const std::uint8_t> chunk,
                                     std::span<const std::span<const float>> planes) {
  Impl &m = *impl_;
  if (Status s = m.check_frame(record, planes); !s)
    return s;
  if (m.info.compression.kind == Compression::Kind::None)
    return m.fail("has compression none: append the codes (append_chunk is for filtered chunks)");
  if (chunk.empty())
    return m.fail("frame " + std::to_string(record.sequence) + " has an empty chunk");
  return m.write_frame(record, planes, [&](hid_t mosaic, std::uint64_t index) {
    const std::array<hsize_t, 3> dims{index + 1, hsize_t(m.info.height), hsize_t(m.info.width)};
    const std::array<hsize_t, 3> offset{index, 0, 0};
    return H5Dset_extent(mosaic, dims.data()) >= 0 &&
           H5Dwrite_chunk(mosaic, H5P_DEFAULT, 0, offset.data(), chunk.size(), chunk.data()) >= 0;
  });
}

const RecordingInfo &RecordingWriter::info() const { return impl_->info; }

Status RecordingWriter::add_loss(const LossRecord &loss) {
  Impl &m = *impl_;
  if (m.closed)
    return m.fail("is closed; no loss can be added");
  QuietHdf5Errors quiet;
  const LossRow row{loss.after_sequence, loss.count, std::uint8_t(loss.cause)};
  if (!append_row(m.losses.get(), m.loss_memory.get(), m.losses_written, {}, &row))
    return m.fail("cannot write /losses row " + std::to_string(m.losses_written));
  m.losses_written += 1;
  m.lost += loss.count;
  if (Status s = layout::write_u64(m.file.get(), "frames_lost", m.lost); !s)
    return m.fail(s.message());
  if (H5Fflush(m.file.get(), H5F_SCOPE_LOCAL) < 0)
    return m.fail("cannot flush the loss after sequence " + std::to_string(loss.after_sequence));
  return {};
}

std::uint64_t RecordingWriter::frames() const { return impl_->frames_written; }
std::uint64_t RecordingWriter::frames_lost() const { return impl_->lost; }

Status RecordingWriter::close(bool complete) {
  Impl &m = *impl_;
  if (m.closed)
    return m.fail("is already closed");
  m.closed = true;
  QuietHdf5Errors quiet;
  Status attributes = layout::write_u8(m.file.get(), "complete", complete ? 1 : 0);
  if (attributes)
    attributes = layout::write_u64(m.file.get(), "frames_lost", m.lost);
  m.planes.clear();
  // Every handle is closed, whatever the others did (no short-circuit).
  bool closed = m.mosaic.close();
  closed = m.frames.close() && closed;
  closed = m.losses.close() && closed;
  closed = m.file.close() && closed;
  if (!attributes)
    return m.fail(attributes.message());
  if (!closed)
    return m.fail("cannot be closed (disk full?)");
  return {};
}

} // namespace polar::recording
