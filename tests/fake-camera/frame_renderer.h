#pragma once
// Renders and encodes the camera's frames, one frame ahead of the camera thread.
//
// ArvGvFakeCamera calls its fill callback on the thread that also paces and sends frames
// and answers GVCP, so a full-sensor render there would stall everything. Instead, when
// the callback takes frame k it asks for frame k + 1 with the same settings, which a worker
// renders (rows split over several threads) while the camera sends frame k and sleeps.
// A request that was not predicted (settings changed, a frame-id jump) renders at once.
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "capture_settings.h"
#include "core/image.h"
#include "core/status.h"
#include "scene/scene.h"

namespace polar::fake_camera {

// With `prerender` N > 0 (--prerender), frame index i is rendered as scene frame i mod N,
// and each of those N renders is kept (per settings: a change of window, format or
// exposure starts over) and served again by copying: after the first N frames the camera
// costs a copy per frame instead of a render, so it can serve full-resolution frames at
// camera rates without taking the cores from the process under test.
class FrameRenderer {
public:
  FrameRenderer(const scene::Scene &scene, int render_threads, int prerender = 0);
  ~FrameRenderer(); // cancels and joins the worker
  FrameRenderer(const FrameRenderer &) = delete;
  FrameRenderer &operator=(const FrameRenderer &) = delete;

  // The camera bytes of frame `index` under `settings` (swapped into `out`). Waits for the
  // worker when it is rendering exactly that frame. Errors: bad settings (region outside
  // the sensor, unknown pixel format, zero exposure), or the renderer is being destroyed.
  Status take(std::uint64_t index, const CaptureSettings &settings, std::vector<std::uint8_t> &out);
  // Starts rendering a frame that take() will probably ask for next.
  void prefetch(std::uint64_t index, const CaptureSettings &settings);

  // Wall time of the last render + encode, in milliseconds.
  double last_render_ms() const;
  // With prerender: how many of the N frames are kept for the current settings.
  int prerendered() const;

private:
  struct Job {
    std::uint64_t index = 0;
    CaptureSettings settings;
    bool operator==(const Job &) const = default;
  };
  enum class State { Idle, Queued, Rendering, Done };

  Status render(const Job &job, ImageF &mosaic, std::vector<std::uint8_t> &bytes);
  Status take_rendered(std::uint64_t index, const CaptureSettings &settings, std::vector<std::uint8_t> &out);
  void worker_loop();

  const scene::Scene &scene_;
  const int render_threads_;

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  State state_ = State::Idle;
  Job job_;
  Status job_status_;
  std::vector<std::uint8_t> job_bytes_;
  bool cancelled_ = false;
  bool stop_ = false;
  double last_render_ms_ = 0.0;

  // prerender: the kept frames (index mod N) of `cache_settings_`; guarded by mutex_.
  const int prerender_;
  CaptureSettings cache_settings_;
  std::vector<std::vector<std::uint8_t>> cache_;
  int cached_ = 0;
  // The kept frame for `index` under `settings` into `out`; false if there is none (yet).
  bool from_cache(std::uint64_t index, const CaptureSettings &settings, std::vector<std::uint8_t> &out);
  void keep(std::uint64_t index, const CaptureSettings &settings, const std::vector<std::uint8_t> &bytes);

  ImageF worker_mosaic_; // used by the worker only
  ImageF inline_mosaic_; // used by take() only
  std::thread worker_;
};

} // namespace polar::fake_camera
