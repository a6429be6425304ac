#include "recording/frame_recorder.h"

#include <pthread.h>

#include <algorithm>
#include <chrono>

#include "recording/mosaic_chunk.h"

namespace polar::recording {

namespace {
constexpr std::size_t kTimings = 1024;
constexpr std::size_t kSpareBuffers = 4;
} // namespace

std::unique_ptr<FrameRecorder> FrameRecorder::start(std::unique_ptr<RecordingWriter> writer,
                                                    std::size_t queue_frames, int encoders) {
  return std::unique_ptr<FrameRecorder>(new FrameRecorder(std::move(writer), queue_frames, encoders));
}

FrameRecorder::FrameRecorder(std::unique_ptr<RecordingWriter> writer, std::size_t queue_frames, int encoders)
    : writer_(std::move(writer)), capacity_(std::max<std::size_t>(queue_frames, 1)) {
  stats_.capacity = capacity_;
  stats_.written = writer_->frames(); // a resumed file's frames
  stats_.lost = writer_->frames_lost();
  write_ms_.reserve(kTimings);
  if (writer_->info().compression.kind != Compression::Kind::None) {
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    stats_.encoders = encoders > 0 ? std::min(encoders, 8) : std::clamp(cores / 2, 1, 8);
  }
  thread_ = std::thread([this] { run(); });
  for (int i = 0; i < stats_.encoders; ++i)
    encoders_.emplace_back([this] { encode(); });
}

FrameRecorder::~FrameRecorder() { (void)finish(false); }

void FrameRecorder::fail_locked(const std::string &message) {
  if (stats_.first_error.empty())
    stats_.first_error = message;
}

bool FrameRecorder::offer(FrameRecord record, std::vector<std::uint16_t> codes,
                          std::vector<std::vector<float>> planes) {
  std::lock_guard lock(mutex_);
  if (stopping_ || stats_.failed())
    return false;
  if (queued_frames_ >= capacity_) {
    // Dropped here; the loss row goes in ahead of the next queued frame.
    ++pending_drops_;
    ++stats_.queue_full;
    ++stats_.lost;
    if (spare_.size() < kSpareBuffers)
      spare_.push_back(std::move(codes));
    return false;
  }
  if (pending_drops_ > 0) {
    Item loss;
    loss.is_loss = true;
    loss.loss = LossRecord{last_sequence_, pending_drops_, LossCause::WriterQueueFull};
    queue_.push_back(std::move(loss));
    record.lost_before += pending_drops_;
    pending_drops_ = 0;
  }
  last_sequence_ = record.sequence;
  Item item;
  item.record = record;
  item.codes = std::move(codes);
  item.planes = std::move(planes);
  if (stats_.encoders > 0)
    item.chunk_state = Item::Chunk::Waiting;
  queue_.push_back(std::move(item));
  ++queued_frames_;
  wake_.notify_all();
  return true;
}

void FrameRecorder::note_loss(LossRecord loss) {
  std::lock_guard lock(mutex_);
  if (stopping_ || stats_.failed() || loss.count == 0)
    return;
  stats_.lost += loss.count;
  Item item;
  item.is_loss = true;
  item.loss = loss;
  queue_.push_back(std::move(item));
  wake_.notify_all();
}

std::vector<std::uint16_t> FrameRecorder::spare_codes() {
  std::lock_guard lock(mutex_);
  if (spare_.empty())
    return {};
  std::vector<std::uint16_t> codes = std::move(spare_.back());
  spare_.pop_back();
  return codes;
}

// Compresses the oldest waiting frame's chunk, any number of these side by side; the writer
// thread takes the frames in order once each is ready. Items are not moved while encoded: a
// deque keeps its elements in place when the ends change, and the writer pops only ready ones.
void FrameRecorder::encode() {
  pthread_setname_np(pthread_self(), "polar-rec-zip");
  const Compression compression = writer_->info().compression;
  const std::uint16_t max_code = std::uint16_t((1u << writer_->info().pixel_bits) - 1);
  std::unique_lock lock(mutex_);
  for (;;) {
    Item *next = nullptr;
    wake_.wait(lock, [&] {
      for (Item &item : queue_)
        if (item.chunk_state == Item::Chunk::Waiting) {
          next = &item;
          return true;
        }
      return stopping_;
    });
    if (!next)
      return;
    next->chunk_state = Item::Chunk::Encoding;
    const bool failed = stats_.failed();
    lock.unlock();
    // After a failure nothing more is written: the frame is only marked ready to be discarded.
    Status encoded = failed ? Status() : encode_mosaic_chunk(compression, next->codes, max_code, next->chunk);
    lock.lock();
    next->encoded = std::move(encoded);
    next->chunk_state = Item::Chunk::Ready;
    wake_.notify_all();
  }
}

void FrameRecorder::set_paused(bool paused) {
  std::lock_guard lock(mutex_);
  paused_ = paused;
  wake_.notify_all();
}

FrameRecorder::Stats FrameRecorder::stats() const {
  std::lock_guard lock(mutex_);
  Stats s = stats_;
  s.queue_depth = queued_frames_;
  if (!write_ms_.empty()) {
    std::vector<double> sorted = write_ms_;
    std::sort(sorted.begin(), sorted.end());
    s.write_ms_median = sorted[sorted.size() / 2];
    s.write_ms_p99 = sorted[std::min(sorted.size() - 1, sorted.size() * 99 / 100)];
  }
  return s;
}

void FrameRecorder::run() {
  pthread_setname_np(pthread_self(), "polar-recorder");
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return (stopping_ || !paused_) && (queue_.empty() ? stopping_ : ready(queue_.front())); });
    if (queue_.empty() || !ready(queue_.front()) || (paused_ && !stopping_)) {
      if (stopping_)
        return;
      continue;
    }
    Item item = std::move(queue_.front());
    queue_.pop_front();
    const bool failed = stats_.failed();
    lock.unlock();

    // After a failure the queue is only emptied: nothing more goes into the file.
    Status written;
    double ms = 0;
    if (!failed) {
      const auto t0 = std::chrono::steady_clock::now();
      if (item.is_loss) {
        written = writer_->add_loss(item.loss);
      } else {
        std::vector<std::span<const float>> planes(item.planes.begin(), item.planes.end());
        if (item.chunk_state == Item::Chunk::None)
          written = writer_->append(item.record, item.codes, planes);
        else if (!item.encoded)
          written = Status::error("recording: frame " + std::to_string(item.record.sequence) + ": " +
                                  item.encoded.message());
        else
          written = writer_->append_chunk(item.record, item.chunk, planes);
      }
      ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    }

    lock.lock();
    if (!item.is_loss) {
      --queued_frames_;
      if (!failed && written) {
        ++stats_.written;
        stats_.bytes += item.codes.size() * sizeof(std::uint16_t);
        if (write_ms_.size() < kTimings)
          write_ms_.push_back(ms);
        else
          write_ms_[write_ms_next_] = ms;
        write_ms_next_ = (write_ms_next_ + 1) % kTimings;
      }
      if (spare_.size() < kSpareBuffers)
        spare_.push_back(std::move(item.codes));
    }
    if (!written)
      fail_locked(written.message());
  }
}

Status FrameRecorder::finish(bool complete) {
  {
    std::lock_guard lock(mutex_);
    if (finished_)
      return finish_status_;
    finished_ = true;
    // Drops after the last queued frame still get their row.
    if (pending_drops_ > 0) {
      Item loss;
      loss.is_loss = true;
      loss.loss = LossRecord{last_sequence_, pending_drops_, LossCause::WriterQueueFull};
      queue_.push_back(std::move(loss));
      pending_drops_ = 0;
    }
    stopping_ = true;
    wake_.notify_all();
  }
  thread_.join();
  for (std::thread &t : encoders_)
    t.join();
  std::lock_guard lock(mutex_);
  Status closed = writer_->close(complete && !stats_.failed());
  if (stats_.failed())
    finish_status_ = Status::error(stats_.first_error);
  else if (!closed) {
    finish_status_ = closed;
    fail_locked(closed.message());
  }
  return finish_status_;
}

} // namespace polar::recording
