#pragma once
// The version 1 layout's names, row types and attribute I/O, shared by the writer and the
// reader (docs/recording.md). Internal to the recording layer.
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"
#include "recording/hdf5_handle.h"
#include "recording/recording_file.h"

namespace polar::recording::layout {

inline constexpr const char *kMosaic = "mosaic";
inline constexpr const char *kFrames = "frames";
inline constexpr const char *kLosses = "losses";
inline constexpr const char *kPlanes = "planes";
// Largest frame a reader allocates for (a hostile file's 65536x65536 would be 8 GiB).
inline constexpr std::uint64_t kMaxPixels = std::uint64_t(1) << 28;
inline constexpr std::uint64_t kMaxLosses = std::uint64_t(1) << 20; // rows a reader loads at open

// One /frames row in memory; the file's type is the packed compound of the same fields in
// this order (frame_type(true)); HDF5 converts between the two by field name.
struct FrameRow {
  std::uint64_t frame_id, sequence, session, timestamp_ns, host_timestamp_ns;
  double exposure_us, gain_db;
  std::uint8_t phase_dx, phase_dy;
  std::uint64_t lost_before;
};
struct LossRow {
  std::uint64_t after_sequence, count;
  std::uint8_t cause;
};

FrameRow to_row(const FrameRecord &record);
FrameRecord from_row(const FrameRow &row);

// The compound types: `file` packed little-endian (what is written), else this machine's structs.
Hdf5Handle frame_type(bool file);
Hdf5Handle loss_type(bool file);
// Checks a dataset's compound type has the fields of `expected` with the same class, size and
// sign (by name; extra fields are allowed); the error names the dataset and field.
Status check_compound(hid_t type, hid_t expected, const std::string &dataset);

// Root attributes (scalars): strings as variable-length UTF-8.
Status write_string(hid_t object, const char *name, const std::string &value);
Status write_int(hid_t object, const char *name, int value);             // int32
Status write_u8(hid_t object, const char *name, std::uint8_t value);     // uint8
Status write_u64(hid_t object, const char *name, std::uint64_t value);   // uint64
// Reading accepts variable- or fixed-length strings and any integer type of the value's
// range; errors name the attribute and what was found.
Result<std::string> read_string(hid_t object, const char *name);
Result<std::int64_t> read_integer(hid_t object, const char *name);

// Writes every root attribute of `info` (complete = 0, frames_lost = 0).
Status write_info(hid_t file, const RecordingInfo &info);
// Reads and checks them (format name and version, sizes, bits, compression, planes).
Status read_info(hid_t file, RecordingInfo &info, bool &complete, std::uint64_t &frames_lost);
// Checks `info` as create() accepts it; the error names the field.
Status validate_info(const RecordingInfo &info);

std::string join_planes(const std::vector<std::string> &planes); // "s0,aolp,dolp"

} // namespace polar::recording::layout
