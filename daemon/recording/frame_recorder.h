#pragma once
// A recording's writer thread behind a bounded queue: the frame source (polarctl record's
// receiving loop, polard's camera tap) offers frames without ever waiting on the disk; a frame
// that finds the queue full is dropped, counted, and written into the file as a
// writer_queue_full loss (and in the next recorded frame's lost_before). Never silent: a write
// error stops recording and is reported by stats() and finish().
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/status.h"
#include "recording/recording_file.h"

namespace polar::recording {

class FrameRecorder {
public:
  struct Stats {
    std::uint64_t written = 0;    // frames in the file
    std::uint64_t lost = 0;       // frames lost, every cause (queue full and noted losses)
    std::uint64_t queue_full = 0; // of those, dropped here because the queue was full
    std::size_t queue_depth = 0;  // frames waiting to be written
    std::size_t capacity = 0;     // queue_frames
    std::uint64_t bytes = 0;      // sensor code bytes written (before compression)
    double write_ms_median = 0, write_ms_p99 = 0; // per frame, over the last 1024 frames (the writer's
                                                  // time; a compressed frame's encoding is not in it)
    int encoders = 0;             // threads compressing /mosaic chunks (0: compression none)
    std::string first_error;      // empty while every write succeeded
    bool failed() const { return !first_error.empty(); }
  };

  // Starts the writer thread ("polar-recorder") on `writer`; queue_frames >= 1 (0 is taken as 1).
  // With compression, `encoders` threads ("polar-rec-zip") compress queued frames' chunks side by
  // side (recording/mosaic_chunk.h), written in order by the writer thread: zlib on one core is
  // far slower than a camera. 0: half the cores, 1..8; ignored for compression none.
  static std::unique_ptr<FrameRecorder> start(std::unique_ptr<RecordingWriter> writer, std::size_t queue_frames,
                                              int encoders = 0);
  ~FrameRecorder(); // finish(false) if finish() was not called
  FrameRecorder(const FrameRecorder &) = delete;
  FrameRecorder &operator=(const FrameRecorder &) = delete;

  // Queues a frame (codes: width*height; planes: one per RecordingInfo::planes name, or none when
  // the file has none). Never blocks on the disk. False when the frame was not queued: the
  // queue was full (counted as a loss), a write failed, or finish() was called.
  bool offer(FrameRecord record, std::vector<std::uint16_t> codes, std::vector<std::vector<float>> planes = {});
  // A loss the source saw (a sequence gap, a restart): written into /losses in frame order.
  // The source adds it to the next offered frame's lost_before itself.
  void note_loss(LossRecord loss);
  // A codes buffer to fill for the next offer(): a written frame's storage when one is free
  // (so the frame path does not allocate), else an empty vector.
  std::vector<std::uint16_t> spare_codes();

  // While paused the writer thread takes nothing from the queue (finish() ends a pause): lets a
  // test fill the queue deterministically.
  void set_paused(bool paused);

  Stats stats() const;
  // Writes what is queued, then closes the file (complete only when asked and nothing failed).
  // The first error of any write or of the close; later calls return the same result.
  Status finish(bool complete);

private:
  struct Item {
    enum class Chunk { None, Waiting, Encoding, Ready } chunk_state = Chunk::None;
    bool is_loss = false;
    LossRecord loss;
    FrameRecord record;
    std::vector<std::uint16_t> codes;
    std::vector<std::vector<float>> planes;
    std::vector<std::uint8_t> chunk; // the encoded /mosaic chunk (compression only)
    Status encoded;
  };
  FrameRecorder(std::unique_ptr<RecordingWriter> writer, std::size_t queue_frames, int encoders);
  void run();
  void encode();
  bool ready(const Item &item) const { return item.chunk_state == Item::Chunk::None || item.chunk_state == Item::Chunk::Ready; }
  void fail_locked(const std::string &message);

  std::unique_ptr<RecordingWriter> writer_;
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Item> queue_;
  std::size_t queued_frames_ = 0;
  std::vector<std::vector<std::uint16_t>> spare_;
  // Frames dropped since the last queued one (one loss row per run of drops).
  std::uint64_t pending_drops_ = 0;
  std::uint64_t last_sequence_ = 0; // of the last frame queued
  bool stopping_ = false;
  bool paused_ = false;
  bool finished_ = false;
  Status finish_status_;
  Stats stats_;
  std::vector<double> write_ms_; // ring of the last 1024
  std::size_t write_ms_next_ = 0;
  std::thread thread_;
  std::vector<std::thread> encoders_;
};

} // namespace polar::recording
