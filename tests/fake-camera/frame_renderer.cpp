#include "frame_renderer.h"

#include <chrono>
#include <algorithm>
#include <cstdio>
#include <string>

#include "scene/render.h"

namespace polar::fake_camera {

FrameRenderer::FrameRenderer(const scene::Scene &scene, int render_threads, int prerender)
    : scene_(scene), render_threads_(render_threads < 1 ? 1 : render_threads), prerender_(std::max(prerender, 0)) {
  worker_ = std::thread([this] { worker_loop(); });
}

FrameRenderer::~FrameRenderer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    cancelled_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

double FrameRenderer::last_render_ms() const {
  std::lock_guard lock(mutex_);
  return last_render_ms_;
}

Status FrameRenderer::render(const Job &job, ImageF &mosaic, std::vector<std::uint8_t> &bytes) {
  const auto start = std::chrono::steady_clock::now();
  const auto name = pixel_format_name(job.settings.pixel_format);
  if (!name)
    return Status::error("PixelFormat register holds 0x" + [&] {
      char hex[16];
      std::snprintf(hex, sizeof hex, "%08x", job.settings.pixel_format);
      return std::string(hex);
    }() + ", which is not one of " + pixel_format_code_names());
  const auto format = find_pixel_format(*name);
  if (!format)
    return format.status();
  if (Status st = scene::render_frame(scene_, job.index, job.settings.region, job.settings.exposure(), mosaic,
                                      nullptr, render_threads_);
      !st)
    return st;
  encode_mosaic(**format, mosaic, bytes);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::lock_guard lock(mutex_);
  last_render_ms_ = ms;
  return {};
}

void FrameRenderer::worker_loop() {
  std::vector<std::uint8_t> bytes;
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stop_ || state_ == State::Queued; });
    if (stop_)
      return;
    state_ = State::Rendering;
    const Job job = job_;
    lock.unlock();
    Status st = render(job, worker_mosaic_, bytes);
    lock.lock();
    job_bytes_.swap(bytes);
    job_status_ = std::move(st);
    state_ = State::Done;
    changed_.notify_all();
  }
}

int FrameRenderer::prerendered() const {
  std::lock_guard lock(mutex_);
  return cached_;
}

bool FrameRenderer::from_cache(std::uint64_t index, const CaptureSettings &settings, std::vector<std::uint8_t> &out) {
  std::lock_guard lock(mutex_);
  if (cache_.empty() || !(cache_settings_ == settings))
    return false;
  const auto &kept = cache_[std::size_t(index)];
  if (kept.empty())
    return false;
  out.assign(kept.begin(), kept.end());
  return true;
}

void FrameRenderer::keep(std::uint64_t index, const CaptureSettings &settings, const std::vector<std::uint8_t> &bytes) {
  std::lock_guard lock(mutex_);
  if (cache_.empty() || !(cache_settings_ == settings)) {
    // New settings: the frames kept for the old ones are of no use any more.
    cache_.assign(std::size_t(prerender_), {});
    cache_settings_ = settings;
    cached_ = 0;
  }
  auto &slot = cache_[std::size_t(index)];
  if (slot.empty() && !bytes.empty()) {
    slot = bytes;
    ++cached_;
  }
}

Status FrameRenderer::take(std::uint64_t index, const CaptureSettings &settings, std::vector<std::uint8_t> &out) {
  if (prerender_ > 0) {
    index %= std::uint64_t(prerender_);
    if (from_cache(index, settings, out))
      return {};
    Status st = take_rendered(index, settings, out);
    if (st)
      keep(index, settings, out);
    return st;
  }
  return take_rendered(index, settings, out);
}

Status FrameRenderer::take_rendered(std::uint64_t index, const CaptureSettings &settings,
                                    std::vector<std::uint8_t> &out) {
  const Job want{index, settings};
  {
    std::unique_lock lock(mutex_);
    if (cancelled_)
      return Status::error("frame renderer cancelled");
    if (state_ != State::Idle && job_ == want) {
      changed_.wait(lock, [&] { return cancelled_ || state_ == State::Done; });
      if (state_ != State::Done)
        return Status::error("frame renderer cancelled");
      out.swap(job_bytes_);
      state_ = State::Idle;
      return std::move(job_status_);
    }
    // Not predicted. Drop a queued guess; let a running one finish so that two renders do
    // not compete for the CPU.
    if (state_ == State::Queued)
      state_ = State::Idle;
    changed_.wait(lock, [&] { return cancelled_ || state_ != State::Rendering; });
    if (cancelled_)
      return Status::error("frame renderer cancelled");
    state_ = State::Idle;
  }
  return render(want, inline_mosaic_, out);
}

void FrameRenderer::prefetch(std::uint64_t index, const CaptureSettings &settings) {
  if (prerender_ > 0)
    index %= std::uint64_t(prerender_);
  {
    std::lock_guard lock(mutex_);
    if (cancelled_ || state_ == State::Rendering)
      return;
    if (prerender_ > 0 && !cache_.empty() && cache_settings_ == settings && !cache_[std::size_t(index)].empty())
      return; // kept already: nothing to render
    job_ = Job{index, settings};
    state_ = State::Queued;
  }
  changed_.notify_all();
}

} // namespace polar::fake_camera
