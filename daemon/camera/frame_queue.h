#pragma once
// The bounded hand-off between the thread that owns the camera and the consumer (the
// pipeline). Frames move by swapping, never by copying or allocating: push() swaps the
// producer's filled frame into a slot and hands the producer back the storage of the
// frame it displaced; pop() swaps a queued frame with the consumer's old one. After
// warm-up no memory is allocated, and the queue never holds more than `capacity`
// frames, whatever the consumer does.
//
// When full, DropOldest discards the oldest queued frame (latest data wins, the usual
// choice for live video), DropNewest discards the incoming one. Every drop is counted.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "camera/frame_tap.h"
#include "camera/raw_frame.h"
#include "config/daemon_config.h"

namespace polar::camera {

class FrameQueue {
public:
  // capacity is clamped to at least 1.
  explicit FrameQueue(int capacity, DropPolicy policy = DropPolicy::DropOldest);

  // Queues `frame` (by swap), after showing it to the tap (camera/frame_tap.h). Afterwards `frame` holds reusable storage: the displaced
  // oldest frame, the rejected one, or an empty recycled frame. Returns false when a
  // frame was dropped because the queue was full.
  bool push(RawFrame &frame);
  // Waits up to `timeout` for a frame; on success `out` holds it and its previous
  // storage is kept for reuse. False on timeout or after close().
  bool pop(RawFrame &out, std::chrono::milliseconds timeout);
  // As pop(), but takes the NEWEST queued frame and discards the older ones (their storage
  // stays in the ring for later pushes): the latest-frame-wins intake of the pipeline
  // ([demosaic] overload = latest, pipeline/frame_pipeline.h). `skipped` is set to the number
  // discarded; they are not counted in dropped(), the caller counts them as skipped. The
  // frames left are never reordered: what is taken is newer than everything taken before.
  bool pop_latest(RawFrame &out, std::chrono::milliseconds timeout, std::uint64_t &skipped);
  // Wakes every waiting pop() and makes later ones return at once (once empty).
  void close();
  // Discards queued frames (e.g. after a geometry change), counting nothing.
  void clear();

  // Sees every frame pushed, before the queue can drop it (the daemon-side recorder).
  FrameTap &tap() { return tap_; }

  int capacity() const { return capacity_; }
  int size() const;
  std::uint64_t dropped() const;

private:
  const int capacity_;
  const DropPolicy policy_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::vector<RawFrame> ring_; // capacity slots; queued frames are ring_[(head_ + i) % capacity]
  int head_ = 0, count_ = 0;
  std::uint64_t dropped_ = 0;
  bool closed_ = false;
  FrameTap tap_;
};

} // namespace polar::camera
