// The batch loop (client/batch_runner.h): reader thread -> demosaicer pool -> writing thread.
#include "batch_runner.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <sys/mman.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace polarctl {
namespace {

using polar::Status;
using Clock = std::chrono::steady_clock;

struct Slot {
  std::uint64_t index = 0;
  BatchFrame frame;
  polar::ImageF mosaic;
  polar::PolarPlanes planes;
  Status status;
};

// The hand-over between the three: free slots to the reader, computed slots (in order) to
// the writer. One mutex; nobody holds it while reading, computing or writing.
struct Exchange {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Slot *> free, computed;
  std::uint64_t submitted = 0;
  bool reader_done = false;
  bool abort = false; // a write error: the reader stops
  Status read_error;
  double read_seconds = 0;
};

void read_frames(const BatchSource &source, polar::FrameDemosaicer &demosaicer, std::uint64_t first,
                 std::uint64_t end, const BatchRunOptions &options, Exchange &x) {
  const float scale = 1.0f / float((1u << source.info().pixel_bits) - 1u);
  const int width = source.info().width, height = source.info().height;
  for (std::uint64_t i = first; i < end; ++i) {
    if (options.stop_requested && options.stop_requested())
      break;
    Slot *slot = nullptr;
    {
      std::unique_lock lock(x.mutex);
      x.changed.wait(lock, [&] { return x.abort || !x.free.empty(); });
      if (x.abort)
        break;
      slot = x.free.front();
      x.free.pop_front();
    }
    slot->index = i;
    const auto read_start = Clock::now();
    Status s = source.read(i, slot->frame);
    if (s.ok() && slot->frame.codes.size() != std::size_t(width) * std::size_t(height))
      s = Status::error("frame " + std::to_string(i) + ": " + std::to_string(slot->frame.codes.size()) +
                        " codes, not " + std::to_string(width) + "x" + std::to_string(height));
    if (!s.ok()) {
      std::lock_guard lock(x.mutex);
      x.read_error = s;
      x.free.push_back(slot);
      break;
    }
    // code * (1 / (2^bits - 1)), as polard decodes a camera frame (core/pixel_format.cpp), so a
    // batch computes what polard would have published for the frame.
    slot->mosaic.resize(width, height);
    float *m = slot->mosaic.data();
    const std::uint16_t *c = slot->frame.codes.data();
    for (std::size_t k = 0, n = slot->frame.codes.size(); k < n; ++k)
      m[k] = float(c[k]) * scale;
    {
      std::lock_guard lock(x.mutex);
      ++x.submitted;
      x.read_seconds += std::chrono::duration<double>(Clock::now() - read_start).count();
    }
    demosaicer.submit(slot->mosaic, slot->frame.record.phase, slot->planes, [slot, &x, &options](Status status) {
      if (status.ok() && options.after_demosaic)
        status = options.after_demosaic(slot->frame, slot->mosaic, slot->planes);
      std::lock_guard lock(x.mutex);
      slot->status = std::move(status);
      x.computed.push_back(slot);
      x.changed.notify_all();
    });
  }
  std::lock_guard lock(x.mutex);
  x.reader_done = true;
  x.changed.notify_all();
}

// A slot is ~130 MB at 2448x2048 (codes, mosaic, five planes). Touched first in 4 KiB pages
// that is ~33,000 page faults per slot, measured at ~20 us each on the development VM (a
// tenth of a 100-frame batch's CPU beside the computing); in 2 MiB pages, where the kernel's
// transparent huge pages are "madvise", a few dozen.
void advise_huge_pages(const void *data, std::size_t bytes) {
  const std::uintptr_t page = std::uintptr_t(::sysconf(_SC_PAGESIZE));
  const std::uintptr_t begin = (std::uintptr_t(data) + page - 1) / page * page;
  const std::uintptr_t end = (std::uintptr_t(data) + bytes) / page * page;
  if (end > begin)
    (void)::madvise(reinterpret_cast<void *>(begin), end - begin, MADV_HUGEPAGE); // advice only
}

// Sizes a slot's buffers before their first touch, so that the advice applies to them.
void prepare_slot(Slot &slot, int width, int height) {
  const std::size_t n = std::size_t(width) * std::size_t(height);
  slot.frame.codes.reserve(n); // allocated, not yet touched
  advise_huge_pages(slot.frame.codes.data(), n * sizeof(std::uint16_t));
  slot.mosaic.resize(width, height);
  slot.planes.resize(width, height);
  for (polar::ImageF *image : {&slot.mosaic, &slot.planes.s0, &slot.planes.s1, &slot.planes.s2, &slot.planes.aolp,
                               &slot.planes.dolp})
    advise_huge_pages(image->data(), image->bytes());
}

} // namespace

polar::Result<BatchResult> run_batch(const BatchSource &source, BatchSink &sink, polar::FrameDemosaicer &demosaicer,
                                     const BatchRunOptions &options) {
  BatchResult result;
  const std::uint64_t first = sink.frames_done();
  std::uint64_t end = source.frames();
  if (options.max_frames > 0)
    end = std::min(end, first + options.max_frames);
  std::vector<Slot> slots(std::size_t(std::max(2, options.slots)));
  Exchange x;
  const auto start = Clock::now();
  for (auto &s : slots) {
    prepare_slot(s, source.info().width, source.info().height);
    x.free.push_back(&s);
  }

  std::thread reader(read_frames, std::cref(source), std::ref(demosaicer), first, end, std::cref(options), std::ref(x));
  Status error;
  std::uint64_t delivered = 0;
  BatchProgress progress;
  progress.total = end;
  for (;;) {
    Slot *slot = nullptr;
    {
      std::unique_lock lock(x.mutex);
      x.changed.wait(lock, [&] { return !x.computed.empty() || (x.reader_done && delivered == x.submitted); });
      if (x.computed.empty())
        break;
      slot = x.computed.front();
      x.computed.pop_front();
    }
    ++delivered;
    // After an error the frames still in flight are drained (their slots are in use by
    // the pool), not written: the output ends at the frame before the error.
    if (error.ok()) {
      Status s = slot->status;
      if (!s.ok())
        s = Status::error(source.frame_name(slot->index) + ": " + s.message());
      else {
        const auto write_start = Clock::now();
        s = sink.write(slot->index, slot->frame, slot->planes);
        result.write_seconds += std::chrono::duration<double>(Clock::now() - write_start).count();
      }
      if (!s.ok()) {
        error = s;
        std::lock_guard lock(x.mutex);
        x.abort = true;
      } else {
        ++result.written;
        progress.done = slot->index + 1;
        progress.this_run = result.written;
        progress.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
        if (options.progress)
          options.progress(progress);
      }
    }
    std::lock_guard lock(x.mutex);
    x.free.push_back(slot);
    x.changed.notify_all();
  }
  reader.join();
  result.read_seconds = x.read_seconds;
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (error.ok() && !x.read_error.ok())
    error = x.read_error;
  result.finished = error.ok() && first + result.written == source.frames();
  result.stopped = error.ok() && !result.finished && first + result.written < end;
  if (auto s = sink.finish(result.finished); !s.ok() && error.ok())
    error = s;
  if (!error.ok())
    return error;
  return result;
}

} // namespace polarctl
