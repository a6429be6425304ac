// RecordingReader: reads a version 1 recording, checking every size against the root
// attributes before it allocates or reads (layout: docs/recording.md).
#include <algorithm>
#include <array>
#include <filesystem>

#include "recording/hdf5_handle.h"
#include "recording/recording_file.h"
#include "recording/recording_layout.h"

namespace polar::recording {

struct RecordingReader::Impl {
  std::string path;
  RecordingInfo info;
  bool complete = false;
  std::uint64_t frames = 0, lost = 0;
  std::vector<LossRecord> losses;
  Hdf5Handle file, mosaic, rows;
  std::vector<Hdf5Handle> planes;
  Hdf5Handle frame_memory = layout::frame_type(false);

  Status fail(const std::string &what) const { return Status::error("recording " + path + ": " + what); }
};

namespace {

// A dataset [N, dims...] whose element is `cls` of `size` bytes (unsigned for integers) and whose
// row shape is `row`; returns N.
Result<hsize_t> check_dataset(hid_t dataset, const std::string &name, H5T_class_t cls, std::size_t size,
                              std::span<const hsize_t> row) {
  Hdf5Handle type(H5Dget_type(dataset), H5Tclose);
  if (cls != H5T_COMPOUND) {
    const bool ok = H5Tget_class(type.get()) == cls && H5Tget_size(type.get()) == size &&
                    (cls != H5T_INTEGER || H5Tget_sign(type.get()) == H5T_SGN_NONE);
    if (!ok)
      return Status::error("/" + name + " must hold " + (cls == H5T_FLOAT ? "float" : "unsigned integer") + "s of " +
                           std::to_string(size) + " bytes");
  }
  Hdf5Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != int(row.size()) + 1)
    return Status::error("/" + name + " has " + std::to_string(rank) + " dimensions, expected " +
                         std::to_string(row.size() + 1));
  std::array<hsize_t, 3> dims{};
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  for (std::size_t d = 0; d < row.size(); ++d)
    if (dims[d + 1] != row[d])
      return Status::error("/" + name + " is " + std::to_string(dims[1]) + (row.size() > 1 ? "x" + std::to_string(dims[2]) : "") +
                           " per frame (height x width); the attributes say " + std::to_string(row[0]) +
                           (row.size() > 1 ? "x" + std::to_string(row[1]) : ""));
  return dims[0];
}

Result<Hdf5Handle> open_dataset(hid_t file, const std::string &name) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0)
    return Status::error("/" + name + " is missing");
  H5O_info_t object{};
  if (H5Oget_info_by_name(file, name.c_str(), &object, H5P_DEFAULT) < 0 || object.type != H5O_TYPE_DATASET)
    return Status::error("/" + name + " is not a dataset");
  Hdf5Handle ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok())
    return Status::error("/" + name + " cannot be opened");
  return ds;
}

// Reads `count` elements of row `index` of an [N, ...] dataset into `out`.
bool read_row(hid_t dataset, hid_t memory_type, std::uint64_t index, std::span<const hsize_t> row, void *out) {
  std::vector<hsize_t> start{index}, count{1};
  start.resize(row.size() + 1, 0);
  count.insert(count.end(), row.begin(), row.end());
  Hdf5Handle file_space(H5Dget_space(dataset), H5Sclose);
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0)
    return false;
  Hdf5Handle memory_space(H5Screate_simple(int(count.size()), count.data(), nullptr), H5Sclose);
  return H5Dread(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out) >= 0;
}

} // namespace

RecordingReader::RecordingReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RecordingReader::~RecordingReader() = default;

Result<std::unique_ptr<RecordingReader>> RecordingReader::open(const std::string &path) {
  QuietHdf5Errors quiet;
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return impl->fail("does not exist or is not a file");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    return impl->fail("is not an HDF5 file");
  // Without locking: a recording still being written (its writer holds the lock) can be read.
  Hdf5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_file_locking(fapl.get(), false, true);
  impl->file = Hdf5Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  // A file this process is writing is shared with its writer, whose access properties (locking)
  // it must then match.
  if (!impl->file.ok()) {
    H5Pset_file_locking(fapl.get(), true, true); // as recording_writer.cpp's file_access()
    impl->file = Hdf5Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  }
  if (!impl->file.ok())
    return impl->fail("cannot be opened as HDF5 (truncated or damaged?)");
  if (Status s = layout::read_info(impl->file.get(), impl->info, impl->complete, impl->lost); !s)
    return impl->fail(s.message());

  const std::array<hsize_t, 2> image{hsize_t(impl->info.height), hsize_t(impl->info.width)};
  auto mosaic = open_dataset(impl->file.get(), layout::kMosaic);
  if (!mosaic)
    return impl->fail(mosaic.message());
  auto mosaic_frames = check_dataset(mosaic->get(), layout::kMosaic, H5T_INTEGER, 2, image);
  if (!mosaic_frames)
    return impl->fail(mosaic_frames.message());
  impl->mosaic = std::move(*mosaic);

  auto rows = open_dataset(impl->file.get(), layout::kFrames);
  if (!rows)
    return impl->fail(rows.message());
  auto row_count = check_dataset(rows->get(), layout::kFrames, H5T_COMPOUND, 0, {});
  if (!row_count)
    return impl->fail(row_count.message());
  {
    Hdf5Handle type(H5Dget_type(rows->get()), H5Tclose);
    if (Status s = layout::check_compound(type.get(), impl->frame_memory.get(), layout::kFrames); !s)
      return impl->fail(s.message());
  }
  impl->rows = std::move(*rows);
  impl->frames = std::min<std::uint64_t>(*mosaic_frames, *row_count);

  for (const std::string &name : impl->info.planes) {
    const std::string dataset = std::string(layout::kPlanes) + "/" + name;
    if (H5Lexists(impl->file.get(), layout::kPlanes, H5P_DEFAULT) <= 0)
      return impl->fail("the attribute 'planes' names " + name + " but /planes is missing");
    auto plane = open_dataset(impl->file.get(), dataset);
    if (!plane)
      return impl->fail(plane.message());
    auto plane_frames = is_u8_plane(name) ? check_dataset(plane->get(), dataset, H5T_INTEGER, 1, image)
                                          : check_dataset(plane->get(), dataset, H5T_FLOAT, 4, image);
    if (!plane_frames)
      return impl->fail(plane_frames.message());
    impl->frames = std::min<std::uint64_t>(impl->frames, *plane_frames);
    impl->planes.push_back(std::move(*plane));
  }

  // /losses is small: read and checked whole now (a hostile row count is refused first).
  auto losses = open_dataset(impl->file.get(), layout::kLosses);
  if (!losses)
    return impl->fail(losses.message());
  auto loss_count = check_dataset(losses->get(), layout::kLosses, H5T_COMPOUND, 0, {});
  if (!loss_count)
    return impl->fail(loss_count.message());
  Hdf5Handle loss_memory = layout::loss_type(false);
  {
    Hdf5Handle type(H5Dget_type(losses->get()), H5Tclose);
    if (Status s = layout::check_compound(type.get(), loss_memory.get(), layout::kLosses); !s)
      return impl->fail(s.message());
  }
  if (*loss_count > layout::kMaxLosses)
    return impl->fail("/losses has " + std::to_string(*loss_count) + " rows, more than the " +
                      std::to_string(layout::kMaxLosses) + " a reader accepts");
  std::vector<layout::LossRow> loss_rows(*loss_count);
  if (!loss_rows.empty() &&
      H5Dread(losses->get(), loss_memory.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, loss_rows.data()) < 0)
    return impl->fail("cannot read /losses");
  for (std::size_t i = 0; i < loss_rows.size(); ++i) {
    const layout::LossRow &row = loss_rows[i];
    if (row.cause < 1 || row.cause > 3)
      return impl->fail("/losses row " + std::to_string(i) + " has cause " + std::to_string(row.cause) +
                        "; accepted: 1 (writer_queue_full), 2 (sequence_gap), 3 (source_restarted)");
    impl->losses.push_back(LossRecord{row.after_sequence, row.count, LossCause(row.cause)});
  }
  return std::unique_ptr<RecordingReader>(new RecordingReader(std::move(impl)));
}

const RecordingInfo &RecordingReader::info() const { return impl_->info; }
bool RecordingReader::complete() const { return impl_->complete; }
std::uint64_t RecordingReader::frames() const { return impl_->frames; }
std::uint64_t RecordingReader::frames_lost() const { return impl_->lost; }
std::vector<LossRecord> RecordingReader::losses() const { return impl_->losses; }

Result<FrameRecord> RecordingReader::record(std::uint64_t index) const {
  const Impl &m = *impl_;
  if (index >= m.frames)
    return m.fail("frame " + std::to_string(index) + " does not exist; the recording has " + std::to_string(m.frames) +
                  " complete frames (0.." + std::to_string(m.frames) + ")");
  QuietHdf5Errors quiet;
  layout::FrameRow row{};
  if (!read_row(m.rows.get(), m.frame_memory.get(), index, {}, &row))
    return m.fail("cannot read /frames row " + std::to_string(index));
  if (row.phase_dx > 1 || row.phase_dy > 1)
    return m.fail("/frames row " + std::to_string(index) + " has phase " + std::to_string(row.phase_dx) + "," +
                  std::to_string(row.phase_dy) + "; each must be 0 or 1");
  return layout::from_row(row);
}

Status RecordingReader::read_codes(std::uint64_t index, std::vector<std::uint16_t> &codes) const {
  const Impl &m = *impl_;
  if (index >= m.frames)
    return m.fail("frame " + std::to_string(index) + " does not exist; the recording has " + std::to_string(m.frames) +
                  " complete frames");
  QuietHdf5Errors quiet;
  codes.resize(std::size_t(m.info.width) * std::size_t(m.info.height));
  const std::array<hsize_t, 2> image{hsize_t(m.info.height), hsize_t(m.info.width)};
  if (!read_row(m.mosaic.get(), H5T_NATIVE_UINT16, index, image, codes.data()))
    return m.fail("cannot read /mosaic frame " + std::to_string(index) + " (damaged chunk?)");
  const std::uint16_t max = std::uint16_t((1u << m.info.pixel_bits) - 1);
  if (const auto top = std::max_element(codes.begin(), codes.end()); top != codes.end() && *top > max)
    return m.fail("/mosaic frame " + std::to_string(index) + " has code " + std::to_string(*top) + " above " +
                  std::to_string(max) + " (pixel_bits " + std::to_string(m.info.pixel_bits) + ")");
  return {};
}

Status RecordingReader::read_plane(std::uint64_t index, const std::string &name, std::vector<float> &plane) const {
  const Impl &m = *impl_;
  const auto found = std::find(m.info.planes.begin(), m.info.planes.end(), name);
  if (found == m.info.planes.end())
    return m.fail("has no plane '" + name + "'; its planes: " +
                  (m.info.planes.empty() ? std::string("none") : layout::join_planes(m.info.planes)));
  if (index >= m.frames)
    return m.fail("frame " + std::to_string(index) + " does not exist; the recording has " + std::to_string(m.frames) +
                  " complete frames");
  QuietHdf5Errors quiet;
  plane.resize(std::size_t(m.info.width) * std::size_t(m.info.height));
  const std::array<hsize_t, 2> image{hsize_t(m.info.height), hsize_t(m.info.width)};
  if (!read_row(m.planes[std::size_t(found - m.info.planes.begin())].get(), H5T_NATIVE_FLOAT, index, image,
                plane.data()))
    return m.fail("cannot read /planes/" + name + " frame " + std::to_string(index) + " (damaged chunk?)");
  return {};
}

} // namespace polar::recording
