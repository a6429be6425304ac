#pragma once
// A polard recording: raw mosaics as sensor codes and their per-frame metadata in one
// HDF5 file that h5py and any HDF5 tool read (layout: docs/recording.md, version 1).
//
//   /                 attributes: polard_format = "polard-recording", polard_format_version = 1,
//                     source, created_utc, camera_serial, camera_vendor, camera_model,
//                     pixel_format (GenICam name as delivered), pixel_bits, width, height,
//                     config (text, may be empty), compression, complete (0/1), frames_lost
//   /mosaic           uint16 [N, height, width], one chunk per frame, maxshape [unlimited, H, W]:
//                     sensor codes 0 .. 2^pixel_bits - 1
//   /frames           compound [N] (FrameRecord below), chunked, maxshape [unlimited]
//   /losses           compound [M] (LossRecord below), chunked, maxshape [unlimited]
//   /planes/<name>    optional float32 [N, height, width] per published plane (e.g. "intensity",
//                     "aolp", "dolp"), one chunk per frame; /planes/validity is uint8 (its
//                     values are the bits of docs/confidence.md, is_u8_plane)
//
// Crash safety: a frame is appended as /mosaic (and planes) first, then its /frames row,
// then the file is flushed. A reader takes min(extent of /mosaic, extent of /frames, extent
// of every plane) as the number of complete frames, so a writer killed at any point leaves
// every frame before the kill readable (tested by killing the writer with SIGKILL).
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/mosaic_phase.h"
#include "core/status.h"

namespace polar::recording {

inline constexpr const char *kFormatName = "polard-recording";
inline constexpr int kFormatVersion = 1;

// Lossless filters of /mosaic and planes: HDF5's built-in ones only, so any HDF5 reader
// decompresses them.
struct Compression {
  enum class Kind { None, Deflate, ShuffleDeflate } kind = Kind::None;
  int level = 1; // deflate level 1..9
  // "none", "deflate", "deflate:N", "shuffle-deflate", "shuffle-deflate:N"; the error names the
  // value and the accepted forms.
  static Result<Compression> parse(const std::string &text);
  std::string name() const; // parse() accepts it
};

// True for the planes stored as uint8 rather than float32: "validity" (the confidence bits).
// The writer and reader still take their values as floats (integers 0..255, converted exactly).
bool is_u8_plane(const std::string &name);

// Root attributes: what is the same for every frame of the file.
struct RecordingInfo {
  std::string source;      // "polarctl record", "polard", "polarctl demosaic", ...
  std::string created_utc; // ISO 8601, e.g. "2026-12-18T01:02:03Z"; create() fills it if empty
  std::string camera_serial, camera_vendor, camera_model;
  std::string pixel_format; // GenICam name of the camera's format, e.g. "Mono12p"
  int pixel_bits = 0;       // 8, 10, 12 or 16: codes are 0 .. 2^pixel_bits - 1
  int width = 0, height = 0;
  std::string config; // the daemon's config or any text the source wants kept; may be empty
  Compression compression;
  std::vector<std::string> planes; // names of the /planes/<name> datasets, in order; may be empty
};

// One row of /frames.
struct FrameRecord {
  std::uint64_t frame_id = 0;          // the transport's id
  std::uint64_t sequence = 0;          // polard's frame sequence (1, 2, ...)
  std::uint64_t session = 0;           // camera session (changes on each reopen)
  std::uint64_t timestamp_ns = 0;      // device clock
  std::uint64_t host_timestamp_ns = 0; // host wall clock when the frame completed
  double exposure_us = 0, gain_db = 0;
  MosaicPhase phase;
  std::uint64_t lost_before = 0; // frames lost between the previous recorded frame and this one
};

// One row of /losses: frames that did not reach the file, and why.
enum class LossCause : std::uint8_t {
  WriterQueueFull = 1, // the writer thread could not keep up (bounded queue full)
  SequenceGap = 2,     // the source's sequence jumped (lost upstream: network, daemon drops)
  SourceRestarted = 3, // the source's sequence went back (daemon restarted)
};
const char *loss_cause_name(LossCause cause); // "writer_queue_full", "sequence_gap", "source_restarted"
struct LossRecord {
  std::uint64_t after_sequence = 0; // sequence of the last frame before the loss (0: none yet)
  std::uint64_t count = 0;
  LossCause cause = LossCause::WriterQueueFull;
};

// Writes a new recording. Not thread-safe: one writer thread (recording/frame_recorder.h
// puts one behind a bounded queue).
class RecordingWriter {
public:
  // Creates `path` (it must not exist: the error names it). `info` is validated (size 1..65536,
  // pixel_bits, plane names [a-z0-9_]+) with errors naming the field.
  static Result<std::unique_ptr<RecordingWriter>> create(const std::string &path, const RecordingInfo &info);
  // Reopens an incomplete recording to append to it (resumable output): the datasets are cut
  // back to its complete frames; `info` must match the file's (the error names the field that
  // differs). A complete file is an error that says so.
  static Result<std::unique_ptr<RecordingWriter>> resume(const std::string &path, const RecordingInfo &info);
  ~RecordingWriter(); // closes (complete stays as last set)
  RecordingWriter(const RecordingWriter &) = delete;
  RecordingWriter &operator=(const RecordingWriter &) = delete;

  // Appends one frame: `codes` is width*height sensor codes; `planes` (one per info.planes
  // name, each width*height, or empty when the file has none; a uint8 plane's values are
  // integers 0..255). Flushes the file afterwards.
  Status append(const FrameRecord &record, std::span<const std::uint16_t> codes,
                std::span<const std::span<const float>> planes = {});
  // Appends one frame whose /mosaic chunk is already filtered (recording/mosaic_chunk.h,
  // encode_mosaic_chunk with this file's compression; not for compression none): written with
  // H5Dwrite_chunk, so several threads can compress while one writes. Same order and flushes
  // as append().
  Status append_chunk(const FrameRecord &record, std::span<const std::uint8_t> chunk,
                      std::span<const std::span<const float>> planes = {});
  const RecordingInfo &info() const;
  Status add_loss(const LossRecord &loss); // also adds to frames_lost
  std::uint64_t frames() const;
  std::uint64_t frames_lost() const;
  // Sets complete and frames_lost, flushes and closes the file; later calls fail.
  Status close(bool complete);

private:
  struct Impl;
  explicit RecordingWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Reads a recording (also one still being written, or left by a killed writer: then only the
// complete frames). Every size is checked against the file's attributes before a read, so a
// hostile file gets an error naming the dataset or attribute, never a crash or a huge allocation.
class RecordingReader {
public:
  static Result<std::unique_ptr<RecordingReader>> open(const std::string &path);
  ~RecordingReader();
  RecordingReader(const RecordingReader &) = delete;
  RecordingReader &operator=(const RecordingReader &) = delete;

  const RecordingInfo &info() const;
  bool complete() const;
  std::uint64_t frames() const; // complete frames
  std::uint64_t frames_lost() const;
  std::vector<LossRecord> losses() const;
  Result<FrameRecord> record(std::uint64_t index) const;
  // Sensor codes of frame `index` (resized to width*height).
  Status read_codes(std::uint64_t index, std::vector<std::uint16_t> &codes) const;
  // Plane `name` of frame `index` (resized to width*height; a uint8 plane's values as floats); an
  // error if the file has no such plane.
  Status read_plane(std::uint64_t index, const std::string &name, std::vector<float> &plane) const;

private:
  struct Impl;
  explicit RecordingReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

} // namespace polar::recording
