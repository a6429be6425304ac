#pragma once
// A tap on the camera's frame delivery: one optional callback that sees every good frame the
// supervisor delivers, on the delivering thread, before the frame enters the bounded
// FrameQueue — so also the frames the queue later drops or the pipeline skips under
// overload = latest. The daemon-side recorder (pipeline/frame_recording.h) records through
// it at sensor rate, before the demosaic queue.
//
// The callback runs on the camera's delivery thread (Process: "polar-cam-host"; Thread:
// "polar-camera"): it must not block (copy what it needs and hand it on; never wait for
// disk). clear() returns only once no call of the old callback is running, so its owner
// may be destroyed right after.
#include <atomic>
#include <functional>
#include <mutex>

#include "camera/raw_frame.h"

namespace polar::camera {

class FrameTap {
public:
  using Callback = std::function<void(const RawFrame &)>;

  // Installs `callback` (replacing any), from any thread.
  void set(Callback callback);
  // Removes the callback; waits for a call in progress to return.
  void clear();
  bool active() const { return active_.load(std::memory_order_acquire); }
  // The delivering thread: calls the callback, if any, with `frame`.
  void deliver(const RawFrame &frame);

private:
  std::mutex mutex_; // held while the callback runs: clear() waits for it
  Callback callback_;
  std::atomic<bool> active_{false}; // no lock on the frame path while nothing is tapped
};

} // namespace polar::camera
