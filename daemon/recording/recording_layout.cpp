#include "recording/recording_layout.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <ctime>

#include "core/pixel_format.h"

namespace polar::recording::layout {

FrameRow to_row(const FrameRecord &r) {
  return FrameRow{r.frame_id,    r.sequence,      r.session,     r.timestamp_ns, r.host_timestamp_ns,
                  r.exposure_us, r.gain_db,       r.phase.dx,    r.phase.dy,     r.lost_before};
}

FrameRecord from_row(const FrameRow &row) {
  FrameRecord r;
  r.frame_id = row.frame_id;
  r.sequence = row.sequence;
  r.session = row.session;
  r.timestamp_ns = row.timestamp_ns;
  r.host_timestamp_ns = row.host_timestamp_ns;
  r.exposure_us = row.exposure_us;
  r.gain_db = row.gain_db;
  r.phase = MosaicPhase{row.phase_dx, row.phase_dy};
  r.lost_before = row.lost_before;
  return r;
}

namespace {

struct Field {
  const char *name;
  std::size_t memory_offset;
  hid_t file_type, memory_type;
};

Hdf5Handle compound(bool file, std::size_t memory_size, std::initializer_list<Field> fields) {
  std::size_t size = 0;
  for (const Field &f : fields)
    size += H5Tget_size(f.file_type);
  Hdf5Handle type(H5Tcreate(H5T_COMPOUND, file ? size : memory_size), H5Tclose);
  std::size_t offset = 0;
  for (const Field &f : fields) {
    H5Tinsert(type.get(), f.name, file ? offset : f.memory_offset, file ? f.file_type : f.memory_type);
    offset += H5Tget_size(f.file_type);
  }
  return type;
}

} // namespace

Hdf5Handle frame_type(bool file) {
  return compound(file, sizeof(FrameRow),
                  {{"frame_id", offsetof(FrameRow, frame_id), H5T_STD_U64LE, H5T_NATIVE_UINT64},
                   {"sequence", offsetof(FrameRow, sequence), H5T_STD_U64LE, H5T_NATIVE_UINT64},
                   {"session", offsetof(FrameRow, session), H5T_STD_U64LE, H5T_NATIVE_UINT64},
                   {"timestamp_ns", offsetof(FrameRow, timestamp_ns), H5T_STD_U64LE, H5T_NATIVE_UINT64},
                   {"host_timestamp_ns", offsetof(FrameRow, host_timestamp_ns), H5T_STD_U64LE, H5T_NATIVE_UINT64},
                   {"exposure_us", offsetof(FrameRow, exposure_us), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE},
                   {"gain_db", offsetof(FrameRow, gain_db), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE},
                   {"phase_dx", offsetof(FrameRow, phase_dx), H5T_STD_U8LE, H5T_NATIVE_UINT8},
                   {"phase_dy", offsetof(FrameRow, phase_dy), H5T_STD_U8LE, H5T_NATIVE_UINT8},
                   {"lost_before", offsetof(FrameRow, lost_before), H5T_STD_U64LE, H5T_NATIVE_UINT64}});
}

Hdf5Handle loss_type(bool file) {
  return compound(file, sizeof(LossRow),
                  {{"after_sequence", offsetof(LossRow, after_sequence), H5T_STD_U64LE, H5T_NATIVE_UINT64},
                   {"count", offsetof(LossRow, count), H5T_STD_U64LE, H5T_NATIVE_UINT64},
                   {"cause", offsetof(LossRow, cause), H5T_STD_U8LE, H5T_NATIVE_UINT8}});
}

Status check_compound(hid_t type, hid_t expected, const std::string &dataset) {
  if (H5Tget_class(type) != H5T_COMPOUND)
    return Status::error("/" + dataset + " is not a compound dataset (a table of named fields)");
  const int members = H5Tget_nmembers(expected);
  for (int i = 0; i < members; ++i) {
    char *name = H5Tget_member_name(expected, unsigned(i));
    const std::string field = name ? name : "";
    H5free_memory(name);
    const int index = H5Tget_member_index(type, field.c_str());
    if (index < 0)
      return Status::error("/" + dataset + " has no field '" + field + "'");
    Hdf5Handle got(H5Tget_member_type(type, unsigned(index)), H5Tclose);
    Hdf5Handle want(H5Tget_member_type(expected, unsigned(i)), H5Tclose);
    const H5T_class_t cls = H5Tget_class(want.get());
    const bool same = H5Tget_class(got.get()) == cls && H5Tget_size(got.get()) == H5Tget_size(want.get()) &&
                      (cls != H5T_INTEGER || H5Tget_sign(got.get()) == H5Tget_sign(want.get()));
    if (!same)
      return Status::error("/" + dataset + " field '" + field + "' has the wrong type; expected " +
                           (cls == H5T_FLOAT ? "float" : "unsigned integer") + " of " +
                           std::to_string(H5Tget_size(want.get())) + " bytes");
  }
  return {};
}

namespace {

Status write_scalar(hid_t object, const char *name, hid_t file_type, hid_t memory_type, const void *value) {
  if (H5Aexists(object, name) > 0) {
    Hdf5Handle attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
    if (!attr.ok() || H5Awrite(attr.get(), memory_type, value) < 0)
      return Status::error(std::string("cannot update the attribute '") + name + "'");
    return {};
  }
  Hdf5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Hdf5Handle attr(H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr.get(), memory_type, value) < 0)
    return Status::error(std::string("cannot write the attribute '") + name + "'");
  return {};
}

Hdf5Handle utf8_string_type() {
  Hdf5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

} // namespace

Status write_string(hid_t object, const char *name, const std::string &value) {
  Hdf5Handle type = utf8_string_type();
  const char *text = value.c_str();
  return write_scalar(object, name, type.get(), type.get(), &text);
}

Status write_int(hid_t object, const char *name, int value) {
  const std::int32_t v = value;
  return write_scalar(object, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &v);
}

Status write_u8(hid_t object, const char *name, std::uint8_t value) {
  return write_scalar(object, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, &value);
}

Status write_u64(hid_t object, const char *name, std::uint64_t value) {
  return write_scalar(object, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value);
}

namespace {

// An attribute that exists and holds one element.
Result<Hdf5Handle> open_scalar(hid_t object, const char *name) {
  if (H5Aexists(object, name) <= 0)
    return Status::error(std::string("the attribute '") + name + "' is missing");
  Hdf5Handle attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attr.ok())
    return Status::error(std::string("cannot open the attribute '") + name + "'");
  Hdf5Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    return Status::error(std::string("the attribute '") + name + "' must hold one value");
  return attr;
}

} // namespace

Result<std::string> read_string(hid_t object, const char *name) {
  auto attr = open_scalar(object, name);
  if (!attr)
    return attr.status();
  Hdf5Handle type(H5Aget_type(attr->get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING)
    return Status::error(std::string("the attribute '") + name + "' must be a string");
  if (H5Tis_variable_str(type.get()) > 0) {
    Hdf5Handle memory = utf8_string_type();
    H5Tset_cset(memory.get(), H5Tget_cset(type.get()));
    char *text = nullptr;
    if (H5Aread(attr->get(), memory.get(), &text) < 0)
      return Status::error(std::string("cannot read the attribute '") + name + "'");
    std::string value = text ? text : "";
    H5free_memory(text);
    return value;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > (std::size_t(1) << 24))
    return Status::error(std::string("the attribute '") + name + "' has a string size of " + std::to_string(size) +
                         " bytes (at most 16 MiB)");
  std::string value(size, '\0');
  Hdf5Handle memory(H5Tcopy(type.get()), H5Tclose);
  if (H5Aread(attr->get(), memory.get(), value.data()) < 0)
    return Status::error(std::string("cannot read the attribute '") + name + "'");
  value.resize(std::min(value.find('\0'), value.size()));
  return value;
}

Result<std::int64_t> read_integer(hid_t object, const char *name) {
  auto attr = open_scalar(object, name);
  if (!attr)
    return attr.status();
  Hdf5Handle type(H5Aget_type(attr->get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_INTEGER)
    return Status::error(std::string("the attribute '") + name + "' must be an integer");
  // HDF5 converts any integer type into int64 (a uint64 above 2^63 would clamp: none is valid).
  std::int64_t value = 0;
  if (H5Aread(attr->get(), H5T_NATIVE_INT64, &value) < 0)
    return Status::error(std::string("cannot read the attribute '") + name + "'");
  return value;
}

std::string join_planes(const std::vector<std::string> &planes) {
  std::string text;
  for (const std::string &p : planes)
    text += (text.empty() ? "" : ",") + p;
  return text;
}

namespace {

std::string now_utc() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

bool plane_name_ok(const std::string &name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

constexpr int kMaxSide = 65536;

} // namespace

Status validate_info(const RecordingInfo &info) {
  if (info.width < 1 || info.width > kMaxSide || info.height < 1 || info.height > kMaxSide)
    return Status::error("recording size " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                         " is invalid: width and height must be in 1.." + std::to_string(kMaxSide));
  if (std::uint64_t(info.width) * std::uint64_t(info.height) > kMaxPixels)
    return Status::error("recording size " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                         " is too large: at most " + std::to_string(kMaxPixels) + " pixels a frame");
  if (info.pixel_bits != 8 && info.pixel_bits != 10 && info.pixel_bits != 12 && info.pixel_bits != 16)
    return Status::error("pixel_bits " + std::to_string(info.pixel_bits) + " is invalid; accepted: 8, 10, 12, 16");
  if (info.pixel_format.empty())
    return Status::error("pixel_format is empty; it names the camera's format (e.g. Mono12p)");
  if (auto format = find_pixel_format(info.pixel_format); format.ok() && (*format)->bits != info.pixel_bits)
    return Status::error("pixel_bits " + std::to_string(info.pixel_bits) + " does not match pixel_format " +
                         info.pixel_format + " (" + std::to_string((*format)->bits) + " bits)");
  for (std::size_t i = 0; i < info.planes.size(); ++i) {
    if (!plane_name_ok(info.planes[i]))
      return Status::error("plane name '" + info.planes[i] + "' is invalid; accepted: [a-z0-9_]+");
    if (std::find(info.planes.begin(), info.planes.begin() + std::ptrdiff_t(i), info.planes[i]) !=
        info.planes.begin() + std::ptrdiff_t(i))
      return Status::error("plane name '" + info.planes[i] + "' is listed twice");
  }
  return {};
}

Status write_info(hid_t file, const RecordingInfo &info) {
  const std::string created = info.created_utc.empty() ? now_utc() : info.created_utc;
  const std::pair<const char *, const std::string *> strings[] = {
      {"polard_format", nullptr},         {"source", &info.source},
      {"created_utc", &created},          {"camera_serial", &info.camera_serial},
      {"camera_vendor", &info.camera_vendor}, {"camera_model", &info.camera_model},
      {"pixel_format", &info.pixel_format}, {"config", &info.config}};
  for (const auto &[name, value] : strings)
    if (Status s = write_string(file, name, value ? *value : std::string(kFormatName)); !s)
      return s;
  if (Status s = write_string(file, "compression", info.compression.name()); !s)
    return s;
  if (Status s = write_string(file, "planes", join_planes(info.planes)); !s)
    return s;
  const std::pair<const char *, int> ints[] = {{"polard_format_version", kFormatVersion},
                                               {"pixel_bits", info.pixel_bits},
                                               {"width", info.width},
                                               {"height", info.height}};
  for (const auto &[name, value] : ints)
    if (Status s = write_int(file, name, value); !s)
      return s;
  if (Status s = write_u8(file, "complete", 0); !s)
    return s;
  return write_u64(file, "frames_lost", 0);
}

Status read_info(hid_t file, RecordingInfo &info, bool &complete, std::uint64_t &frames_lost) {
  auto format = read_string(file, "polard_format");
  if (!format)
    return Status::error("not a polard recording: " + format.message());
  if (*format != kFormatName)
    return Status::error("not a polard recording: the attribute 'polard_format' is '" + *format + "', expected '" +
                         kFormatName + "'");
  auto version = read_integer(file, "polard_format_version");
  if (!version)
    return version.status();
  if (*version != kFormatVersion)
    return Status::error("recording format version " + std::to_string(*version) + " is not supported; this build reads " +
                         std::to_string(kFormatVersion));

  const std::pair<const char *, std::string *> strings[] = {
      {"source", &info.source},           {"created_utc", &info.created_utc},
      {"camera_serial", &info.camera_serial}, {"camera_vendor", &info.camera_vendor},
      {"camera_model", &info.camera_model}, {"pixel_format", &info.pixel_format},
      {"config", &info.config}};
  for (const auto &[name, value] : strings) {
    auto text = read_string(file, name);
    if (!text)
      return text.status();
    *value = std::move(*text);
  }
  const std::pair<const char *, int *> ints[] = {
      {"pixel_bits", &info.pixel_bits}, {"width", &info.width}, {"height", &info.height}};
  for (const auto &[name, value] : ints) {
    auto number = read_integer(file, name);
    if (!number)
      return number.status();
    if (*number < 0 || *number > kMaxSide)
      return Status::error(std::string("the attribute '") + name + "' is " + std::to_string(*number) +
                           ", outside 0.." + std::to_string(kMaxSide));
    *value = int(*number);
  }
  auto compression_name = read_string(file, "compression");
  if (!compression_name)
    return compression_name.status();
  auto compression = Compression::parse(*compression_name);
  if (!compression)
    return Status::error("the attribute 'compression': " + compression.message());
  info.compression = *compression;

  // "planes" is optional (an h5py-written file may leave it out when it has none).
  info.planes.clear();
  if (H5Aexists(file, "planes") > 0) {
    auto planes = read_string(file, "planes");
    if (!planes)
      return planes.status();
    for (std::size_t start = 0; start < planes->size();) {
      const std::size_t comma = std::min(planes->find(',', start), planes->size());
      info.planes.push_back(planes->substr(start, comma - start));
      start = comma + 1;
    }
  }
  if (Status s = validate_info(info); !s)
    return Status::error("root attributes: " + s.message());

  auto done = read_integer(file, "complete");
  if (!done)
    return done.status();
  if (*done != 0 && *done != 1)
    return Status::error("the attribute 'complete' is " + std::to_string(*done) + "; accepted: 0, 1");
  complete = *done == 1;
  auto lost = read_integer(file, "frames_lost");
  if (!lost)
    return lost.status();
  if (*lost < 0)
    return Status::error("the attribute 'frames_lost' is negative");
  frames_lost = std::uint64_t(*lost);
  return {};
}

} // namespace polar::recording::layout
