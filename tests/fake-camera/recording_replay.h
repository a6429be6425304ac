#pragma once
// --replay FILE: a polard recording (daemon/recording/recording_file.h) served as the
// camera's frames, in the recorded window, pixel format and mosaic phase.
//
// The recording's sensor codes are read and encoded back into the recorded pixel format on
// a worker thread, a few frames ahead of the camera thread (as FrameRenderer renders ahead):
// ArvGvFakeCamera's one thread also paces frames and answers GVCP, so it must not wait on
// the disk. Frame index i (the camera's own count, frame_index.h) shows recorded frame
// i mod N when looping, frame i until the last one when playing once.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/mosaic_phase.h"
#include "core/pixel_format.h"
#include "core/status.h"
#include "fake_camera_options.h"

namespace polar::recording {
class RecordingReader;
}

namespace polar::fake_camera {

// What the camera takes from the recording: fixed for the whole replay.
struct ReplayInfo {
  std::string path;
  std::uint64_t frames = 0; // complete frames (a killed writer's file: those before the kill)
  bool complete = false;    // the writer closed the file as complete
  int width = 0, height = 0;
  std::string pixel_format;            // GenICam name, one the fake camera serves
  std::uint32_t pixel_format_code = 0; // its PixelFormat register value
  const PixelFormatInfo *format = nullptr;
  MosaicPhase phase;     // of the first frame (the camera serves one phase: OffsetX/Y = dx/dy)
  bool phase_varies = false; // a later frame was recorded with another phase
  double exposure_us = 0, gain_db = 0; // of the first frame, shown in ExposureTime/Gain
  // Mean rate of the host timestamps, (N - 1) / (last - first); none with fewer than two
  // frames or timestamps that do not increase.
  std::optional<double> recorded_fps;
  std::string camera; // "vendor model serial" of the recording's camera, for messages
};

class RecordingReplay {
public:
  // Opens `path` with RecordingReader and checks that the fake camera can serve it: a pixel
  // format of its own with the recorded pixel_bits, width a multiple of 4 and height of 2
  // (ArvGvFakeCamera sizes the payload as Width*Height*bpp/8) of at least 16x2, at least one
  // complete frame. Errors name the file and what is wrong. `read_ahead` frames (>= 1) are
  // kept ready.
  static Result<std::unique_ptr<RecordingReplay>> open(const std::string &path, bool loop, int read_ahead = 4);
  ~RecordingReplay(); // stops and joins the worker
  RecordingReplay(const RecordingReplay &) = delete;
  RecordingReplay &operator=(const RecordingReplay &) = delete;

  const ReplayInfo &info() const { return info_; }
  bool loops() const { return loop_; }
  // The recorded frame that camera frame index `index` shows; none once a replay played
  // once is over.
  std::optional<std::uint64_t> recorded_frame(std::uint64_t index) const;

  // The camera bytes of recorded frame `frame` (< info().frames), swapped into `out`. Waits
  // only when that frame was not read ahead (the first one, a frame-id jump). Errors: the
  // file could not be read (the message names the frame), or the replay is being destroyed.
  Status take(std::uint64_t frame, std::vector<std::uint8_t> &out);

  // Wall time of the last read + encode, in milliseconds.
  double last_read_ms() const;
  // take() calls that found their frame not read yet and waited for it (the first frame, a
  // jump, or a worker slower than the camera: the file or the encode cannot keep up).
  std::uint64_t waits() const;

private:
  RecordingReplay(std::unique_ptr<recording::RecordingReader> reader, ReplayInfo info, bool loop, int read_ahead);
  struct Slot {
    std::uint64_t frame = 0;
    Status status;
    std::vector<std::uint8_t> bytes;
  };
  // The frame read after `frame`; info_.frames when a replay played once is over.
  std::uint64_t after(std::uint64_t frame) const;
  Status read(std::uint64_t frame, std::vector<std::uint8_t> &bytes); // worker only
  void worker_loop();

  const std::unique_ptr<recording::RecordingReader> reader_; // used by the worker only
  const ReplayInfo info_;
  const bool loop_;
  const std::size_t read_ahead_;

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Slot> ready_;                      // consecutive frames in the order they are read
  std::vector<std::vector<std::uint8_t>> spare_; // buffers to reuse
  std::uint64_t next_read_ = 0;                 // the frame the worker reads next
  std::uint64_t generation_ = 0;                // bumped by a jump: a read in flight is stale
  bool reading_ = false;           // the worker is reading reading_frame_ of reading_generation_
  std::uint64_t reading_frame_ = 0;
  std::uint64_t reading_generation_ = 0;
  bool stop_ = false;
  double last_read_ms_ = 0.0;
  std::uint64_t waits_ = 0;

  std::vector<std::uint16_t> codes_; // worker only
  std::thread worker_;
};

// Fits the options to the recording: the window and pixel format become the recording's
// (given ones that differ are refused, naming the option and the recorded value), the
// offsets its mosaic phase, and the frame rate the recorded one unless --fps was given
// (--replay-rate recorded insists on it). Errors name the option.
Status fit_options_to_replay(FakeCameraOptions &options, const ReplayInfo &info);

// The line the camera prints before serving: file, frames, size, format, phase, loop or
// once, the rate and where it came from, and whether the recording is incomplete.
std::string describe_replay(const ReplayInfo &info, const FakeCameraOptions &options);

} // namespace polar::fake_camera
