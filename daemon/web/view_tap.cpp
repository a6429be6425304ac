#include "web/view_tap.h"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "core/log.h"
#include "publish/plane_encoding.h"
#include "views/zip_archive.h"

namespace polar::web {
namespace {

constexpr int kMaxViewWidth = 1280;
constexpr int kWebThreadNiceDelta = 10; // the encoder and snapshot threads: this much nicer than polard

std::size_t index_of(views::View view) { return std::size_t(view); }

// Logs the first failure and every 100th after it, so that a bad frame cannot flood the log.
void warn_rarely(std::atomic<std::uint64_t> &count, const std::string &message) {
  const auto n = ++count;
  if (n == 1 || n % 100 == 0)
    log_warning("http", message + " (" + std::to_string(n) + " so far)");
}
std::atomic<std::uint64_t> view_failures{0}, encode_failures{0};

// Pictures and snapshots are for people watching; frames are the job. On a machine short of
// CPU the scheduler gives the demosaicer's workers the cores first, and viewers see fewer
// pictures rather than the pipeline fewer frames. (Raising a thread's nice value needs no
// privilege; failing to is harmless.)
void run_below_the_pipeline() {
  const auto tid = id_t(syscall(SYS_gettid));
  errno = 0;
  const int nice = getpriority(PRIO_PROCESS, tid); // -1 is a valid nice value: errno tells
  if (errno == 0 && setpriority(PRIO_PROCESS, tid, std::min(19, nice + kWebThreadNiceDelta)) != 0)
    log_warning("http", std::string("could not lower the web view threads' priority: ") + std::strerror(errno));
}

} // namespace

int view_downscale_for(int configured, int width) {
  if (configured > 0)
    return configured;
  for (int f : {1, 2, 4})
    if ((width + f - 1) / f <= kMaxViewWidth)
      return f;
  return 8;
}

Result<ViewFrame> make_view_frame(const v1::FrameHeader &header, const PolarPlanes &planes, int factor) {
  ViewFrame out;
  if (auto s = fill_view_frame(header, planes, factor, out); !s.ok())
    return s;
  return out;
}

Status fill_view_frame(const v1::FrameHeader &header, const PolarPlanes &planes, int factor, ViewFrame &out) {
  for (const auto &[plane, name] : {std::pair{&planes.s0, "intensity"}, {&planes.aolp, "aolp"}, {&planes.dolp, "dolp"}})
    if (plane->empty() || plane->width() != planes.s0.width() || plane->height() != planes.s0.height())
      return Status::error(std::string("view frame: the ") + name + " plane is missing or not the intensity's size");
  out.header = header;
  out.factor = factor;
  out.full_width = planes.s0.width();
  out.full_height = planes.s0.height();
  out.made = std::chrono::steady_clock::now();
  if (factor == 1) {
    out.planes.s0 = planes.s0; // copies into out's storage (Image reuses it)
    out.planes.aolp = planes.aolp;
    out.planes.dolp = planes.dolp;
    out.planes.s1 = {};
    out.planes.s2 = {};
    return {};
  }
  return publish::downscale_planes_into(planes, factor, out.planes);
}

std::shared_ptr<ViewFrame> ViewTap::spare_view_frame() {
  // A spare nobody else holds any more (a viewer's picture, /api/pixel, latest_ all let go):
  // its planes' storage is reused, so a steady stream of pictures allocates nothing.
  for (auto &spare : spares_)
    if (spare.use_count() == 1)
      return spare;
  auto made = std::make_shared<ViewFrame>();
  if (spares_.size() < kSpareViewFrames)
    spares_.push_back(made);
  return made;
}

ViewTap::ViewTap(const HttpConfig &config, HttpCounters &counters, PictureSink sink,
                 std::vector<v1::PlaneKind> snapshot_planes)
    : config_(config), snapshot_planes_(std::move(snapshot_planes)), counters_(counters), sink_(std::move(sink)),
      rate_(config.view_fps) {
  views::make_pictures_on_calling_thread();
  encoder_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "polar-http-enc");
    run_below_the_pipeline();
    encoder_loop();
  });
  snapshotter_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "polar-http-zip");
    run_below_the_pipeline();
    snapshot_loop();
  });
}

ViewTap::~ViewTap() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_encoder_.notify_all();
  {
    std::lock_guard lock(snapshot_mutex_);
    snapshot_stopping_ = true;
  }
  wake_snapshot_.notify_all();
  encoder_.join();
  snapshotter_.join();
}

void ViewTap::add_viewer(views::View view) {
  ++viewers_[index_of(view)];
  ++total_viewers_;
}

void ViewTap::remove_viewer(views::View view) {
  --viewers_[index_of(view)];
  --total_viewers_;
}

std::shared_ptr<const ViewFrame> ViewTap::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

bool ViewTap::request_frame(Clock::time_point deadline, FrameDone done) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || frame_requests_.size() >= kMaxFrameRequests)
      return false;
    frame_requests_.push_back({deadline, std::move(done)});
    frame_wanted_ = true;
  }
  wake_encoder_.notify_one(); // its next wake-up may now be this deadline
  return true;
}

bool ViewTap::request_snapshot(Clock::time_point deadline, SnapshotDone done) {
  {
    std::lock_guard lock(snapshot_mutex_);
    if (snapshot_stopping_ || snapshot_state_ != SnapshotState::Idle)
      return false;
    snapshot_state_ = SnapshotState::Waiting;
    snapshot_deadline_ = deadline;
    snapshot_done_ = std::move(done);
    snapshot_wanted_ = true;
  }
  wake_snapshot_.notify_one();
  return true;
}

void ViewTap::frame_published(const v1::FrameHeader &header, const publish::PlaneSource &source) {
  if (snapshot_wanted_.load(std::memory_order_relaxed))
    capture_snapshot(header, source);
  const bool frame_wanted = frame_wanted_.load();
  if ((total_viewers_.load() <= 0 && !frame_wanted) || encoder_busy_.load() || !source.planes)
    return;
  const auto now = Clock::now();
  // A pending /api/pixel takes the next frame; pictures come at most view_fps.
  if (!frame_wanted && !rate_.ready(now))
    return;
  rate_.take(now);
  // The frame itself goes to the encoder thread, which downscales it there: the publisher
  // thread only takes a reference (the pipeline makes new storage meanwhile), so viewers
  // never lengthen a frame's way through the pipeline.
  encoder_busy_ = true;
  {
    std::lock_guard lock(mutex_);
    waiting_ = PendingFrame{header, source};
  }
  wake_encoder_.notify_one();
}

void ViewTap::encoder_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    const auto now = Clock::now();
    // Requests past their deadline get no frame.
    std::vector<FrameRequest> expired;
    std::erase_if(frame_requests_, [&](FrameRequest &r) {
      if (r.deadline > now)
        return false;
      expired.push_back(std::move(r));
      return true;
    });
    if (frame_requests_.empty())
      frame_wanted_ = false;
    if (!expired.empty()) {
      lock.unlock();
      for (auto &r : expired)
        r.done(nullptr);
      lock.lock();
      continue;
    }
    if (stopping_)
      break;
    if (!waiting_) {
      if (frame_requests_.empty()) {
        wake_encoder_.wait(lock);
      } else {
        auto next = frame_requests_.front().deadline;
        for (const auto &r : frame_requests_)
          next = std::min(next, r.deadline);
        wake_encoder_.wait_until(lock, next);
      }
      continue;
    }
    PendingFrame pending = std::move(*waiting_);
    waiting_.reset();
    lock.unlock();
    const int factor = view_downscale_for(config_.view_downscale, pending.source.planes->width());
    std::shared_ptr<ViewFrame> made = spare_view_frame();
    const Status filled = fill_view_frame(pending.header, *pending.source.planes, factor, *made);
    pending.source = {}; // the pipeline's storage, given back as soon as the view frame exists
    if (!filled.ok()) {
      warn_rarely(view_failures, "frame " + std::to_string(pending.header.frame_id()) + " not shown: " + filled.message());
      encoder_busy_ = false;
      lock.lock();
      continue;
    }
    std::shared_ptr<const ViewFrame> frame = std::move(made);
    lock.lock();
    latest_ = frame;
    std::vector<FrameRequest> answered;
    answered.swap(frame_requests_);
    frame_wanted_ = false;
    lock.unlock();
    for (auto &r : answered)
      r.done(frame);
    for (views::View view : views::kAllViews) {
      if (viewers_[index_of(view)].load() <= 0)
        continue;
      auto jpeg = views::encode_view_jpeg(frame->planes, view, config_.jpeg_quality);
      if (!jpeg) {
        warn_rarely(encode_failures, std::string("the ") + views::view_name(view) + " picture of frame " +
                                         std::to_string(frame->header.frame_id()) + " not encoded: " + jpeg.message());
        continue;
      }
      ++counters_.pictures_encoded;
      auto picture = std::make_shared<ViewPicture>();
      picture->view = view;
      picture->frame_id = frame->header.frame_id();
      picture->jpeg = std::make_shared<const std::vector<std::uint8_t>>(std::move(jpeg).value());
      sink_(std::move(picture));
    }
    encoder_busy_ = false;
    lock.lock();
  }
  // Stopping: whoever still waits hears that no frame comes.
  std::vector<FrameRequest> left;
  left.swap(frame_requests_);
  lock.unlock();
  for (auto &r : left)
    r.done(nullptr);
}

void ViewTap::capture_snapshot(const v1::FrameHeader &header, const publish::PlaneSource &source) {
  // A reference only (the copy is made on the snapshot thread): the publisher thread never
  // spends a full-resolution copy on a download.
  {
    std::lock_guard lock(snapshot_mutex_);
    if (snapshot_state_ != SnapshotState::Waiting)
      return;
    snapshot_frame_ = PendingFrame{header, source};
    snapshot_state_ = SnapshotState::Captured;
    snapshot_wanted_ = false;
  }
  wake_snapshot_.notify_one();
}

namespace {

// As polarctl snapshot gets `kinds` (control/completion.cpp): RAW as U16 sensor codes,
// VALIDITY as its U8 bits, the other planes F32, at full resolution, described in the header.
views::SnapshotImages snapshot_images(const v1::FrameHeader &header, const publish::PlaneSource &source,
                                      const std::vector<v1::PlaneKind> &kinds) {
  views::SnapshotImages images;
  images.header = header;
  images.header.set_decimation(1);
  images.header.clear_planes();
  for (v1::PlaneKind kind : kinds) {
    const bool raw = kind == v1::PLANE_KIND_RAW;
    // Absent planes (and kinds this frame lacks) are absent from the snapshot, as in snapshot_files().
    auto encoded = publish::encode_plane(source, kind, raw ? PlaneDtype::U16 : PlaneDtype::F32);
    if (!encoded)
      continue;
    *images.header.add_planes() = encoded->descriptor;
    if (raw) {
      images.raw_codes.emplace(source.raw->width(), source.raw->height());
      std::memcpy(images.raw_codes->data(), encoded->data, std::min(encoded->bytes, images.raw_codes->bytes()));
    } else if (kind == v1::PLANE_KIND_VALIDITY) {
      images.planes.validity = source.planes->validity;
    } else if (ImageF *to = publish::plane_image(images.planes, kind)) {
      *to = *publish::plane_image(*source.planes, kind);
    }
  }
  return images;
}

} // namespace

namespace {

SnapshotOutcome make_snapshot(const views::SnapshotImages &images) {
  SnapshotOutcome out;
  const std::string serial = images.header.camera_serial().empty() ? "camera" : images.header.camera_serial();
  const std::string folder = "polard-" + serial + "-" + std::to_string(images.header.frame_id());
  auto files = views::snapshot_files(images);
  if (!files) {
    out.error = files.message();
    return out;
  }
  auto zip = views::zip_archive(*files, folder);
  if (!zip) {
    out.error = zip.message();
    return out;
  }
  out.kind = SnapshotOutcome::Kind::Made;
  out.file_name = folder + ".zip";
  out.zip = std::move(zip).value();
  return out;
}

} // namespace

void ViewTap::snapshot_loop() {
  std::unique_lock lock(snapshot_mutex_);
  for (;;) {
    if (snapshot_stopping_) {
      // A capture in progress finishes into the void; the request hears that none comes.
      if (snapshot_state_ != SnapshotState::Idle && snapshot_done_) {
        auto done = std::move(snapshot_done_);
        snapshot_done_ = nullptr;
        snapshot_wanted_ = false;
        lock.unlock();
        done({SnapshotOutcome::Kind::NoFrame, {}, {}, "polard is stopping"});
        lock.lock();
      }
      snapshot_frame_.reset();
      return;
    }
    if (snapshot_state_ == SnapshotState::Waiting) {
      if (Clock::now() >= snapshot_deadline_) {
        snapshot_state_ = SnapshotState::Idle;
        snapshot_wanted_ = false;
        auto done = std::move(snapshot_done_);
        snapshot_done_ = nullptr;
        lock.unlock();
        done({SnapshotOutcome::Kind::NoFrame, {}, {}, "no frame was published in time"});
        lock.lock();
        continue;
      }
      wake_snapshot_.wait_until(lock, snapshot_deadline_);
      continue;
    }
    if (snapshot_state_ == SnapshotState::Captured) {
      PendingFrame frame = std::move(*snapshot_frame_);
      snapshot_frame_.reset();
      snapshot_state_ = SnapshotState::Making;
      auto done = std::move(snapshot_done_);
      snapshot_done_ = nullptr;
      lock.unlock();
      views::SnapshotImages images = snapshot_images(frame.header, frame.source, snapshot_planes_);
      frame.source = {}; // the pipeline's storage, given back once copied
      SnapshotOutcome outcome = make_snapshot(images);
      // Idle before the answer goes out, so that whoever hears it may ask for the next one.
      lock.lock();
      snapshot_state_ = SnapshotState::Idle;
      lock.unlock();
      done(std::move(outcome));
      lock.lock();
      continue;
    }
    wake_snapshot_.wait(lock);
  }
}

} // namespace polar::web
