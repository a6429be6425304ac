#include "pipeline/frame_pipeline.h"

#include <algorithm>
#include <string>

#include "camera/drop_counters.h"
#include "core/log.h"
#include "core/pixel_format.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/demosaic_factory.h"

namespace polar {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kPollInterval = std::chrono::milliseconds(200);

std::int64_t now_ticks() { return Clock::now().time_since_epoch().count(); }
std::uint64_t now_ns() {
  return std::uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count());
}

v1::FilterAngle wire_angle(FilterAngle a) { return v1::FilterAngle(int(a) + 1); }

// The frame's arrival on the host (RawFrame::host_timestamp_ns, CLOCK_REALTIME, stamped when
// the buffer completed) on the steady clock, so that latency includes the wait in the camera
// queue, as the header's processing_latency_ns says; `now` when the stamp is missing or not
// plausible (ahead of now, or over a minute old: a clock step).
Clock::time_point host_arrival(std::uint64_t host_ns) {
  const auto now = Clock::now();
  const auto real_now = std::uint64_t(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  if (host_ns == 0 || host_ns > real_now || real_now - host_ns > 60'000'000'000ull)
    return now;
  return now - std::chrono::nanoseconds(real_now - host_ns);
}

int worker_count(const DaemonConfig &config) {
  return config.demosaic.threads > 0 ? config.demosaic.threads : ThreadPool::default_thread_count();
}

// overload = queue: every worker busy and one more frame decoded and waiting for the pool.
int queue_in_flight(const DaemonConfig &config) { return std::max(2, worker_count(config) + 1); }

// overload = latest: as many frames as the demosaicer runs at once, so that none waits in the
// pool behind another: PFADN spreads one frame's tiles over every worker
// (demosaic/frame_demosaicer.h), a classical method runs one frame per worker.
int latest_in_flight(const DaemonConfig &config, const DemosaicDescription &d) {
  return d.method == "pfadn" ? 1 : std::max(1, d.threads > 0 ? d.threads : worker_count(config));
}

} // namespace

// Frames come back here when their last owner (the pipeline, a snapshot, or ZeroMQ still
// sending a zero-copy plane) lets go; up to `keep` are kept for reuse, the rest freed.
struct FramePipeline::Recycler {
  std::mutex mutex;
  std::vector<std::unique_ptr<PipelineFrame>> free;
  std::size_t keep = 0;
};

FramePipeline::FramePipeline(const DaemonConfig &config, camera::CameraSupervisor &camera,
                             publish::FramePublisher &publisher)
    : config_(config), camera_(camera), publisher_(publisher), overload_(config.queue.overload),
      max_in_flight_(queue_in_flight(config)), done_(std::size_t(max_in_flight_)),
      recycler_(std::make_shared<Recycler>()), want_validity_(config.wants_plane("validity")),
      want_sigma_(config.wants_plane("aolp_sigma")),
      confidence_calibration_(confidence_calibration(config.demosaic.method)) {
  recycler_->keep = std::size_t(max_in_flight_) + 2;
}

Result<std::unique_ptr<FramePipeline>> FramePipeline::create(const DaemonConfig &config,
                                                             const kernels::KernelSet &kernels,
                                                             camera::CameraSupervisor &camera,
                                                             publish::FramePublisher &publisher) {
  std::unique_ptr<FramePipeline> p(new FramePipeline(config, camera, publisher));
  p->pool_ = std::make_shared<ThreadPool>(config.demosaic.threads);
  auto made = make_demosaicer(config.demosaic, kernels, p->pool_);
  if (!made.ok())
    return Status::error("[demosaic] " + made.message());
  p->demosaicer_ = std::move(*made);
  const DemosaicDescription &d = p->demosaicer_->description();
  p->demosaic_info_.set_method(d.method);
  p->demosaic_info_.set_model_name(d.model_name);
  p->demosaic_info_.set_kernel_tier(d.kernel_tier);
  p->demosaic_info_.set_threads(std::uint32_t(d.threads));
  p->demosaic_info_.set_precision(std::string(kernels::precision_name(config.demosaic.precision)));
  p->frames_at_once_ = std::size_t(latest_in_flight(config, d));
  if (p->overload_ == OverloadPolicy::Latest)
    p->max_in_flight_ = std::min(p->max_in_flight_, int(p->frames_at_once_));
  return p;
}

FramePipeline::~FramePipeline() { stop(); }

void FramePipeline::start() {
  stopping_ = false;
  intake_heartbeat_ = publisher_heartbeat_ = now_ticks();
  intake_ = std::thread([this] { intake_loop(); });
  publisher_thread_ = std::thread([this] { publisher_loop(); });
}

void FramePipeline::stop() {
  stopping_ = true;
  slot_free_.notify_all();
  if (intake_.joinable())
    intake_.join();
  if (publisher_thread_.joinable())
    publisher_thread_.join();
  // Frames still in the pool (none once the publisher drained) finish before the pool goes.
  pool_->wait_idle();
  std::lock_guard lock(snapshot_mutex_);
  for (auto &s : snapshots_)
    s(control::ControlError{v1::ERROR_CODE_UNAVAILABLE, "polard is shutting down", ""});
  snapshots_.clear();
}

std::shared_ptr<PipelineFrame> FramePipeline::acquire_frame() {
  std::unique_ptr<PipelineFrame> frame;
  {
    std::lock_guard lock(recycler_->mutex);
    if (!recycler_->free.empty()) {
      frame = std::move(recycler_->free.back());
      recycler_->free.pop_back();
    }
  }
  if (!frame)
    frame = std::make_unique<PipelineFrame>();
  std::weak_ptr<Recycler> weak = recycler_;
  return std::shared_ptr<PipelineFrame>(frame.release(), [weak](PipelineFrame *f) {
    if (auto r = weak.lock()) {
      std::lock_guard lock(r->mutex);
      if (r->free.size() < r->keep) {
        r->free.emplace_back(f);
        return;
      }
    }
    delete f;
  });
}

void FramePipeline::intake_loop() {
  std::shared_ptr<PipelineFrame> frame;
  while (!stopping_) {
    intake_heartbeat_ = now_ticks();
    {
      std::unique_lock lock(slots_mutex_);
      if (!slot_free_.wait_for(lock, kPollInterval, [&] { return in_flight_ < max_in_flight_ || stopping_; }) ||
          stopping_)
        continue;
    }
    if (!frame)
      frame = acquire_frame();
    if (overload_ == OverloadPolicy::Latest) {
      std::uint64_t skipped = 0;
      const bool got = camera_.queue().pop_latest(frame->raw, kPollInterval, skipped);
      frames_skipped_ += skipped;
      if (!got)
        continue;
    } else if (!camera_.next_frame(frame->raw, kPollInterval)) {
      continue;
    }
    frame->arrival = host_arrival(frame->raw.host_timestamp_ns);
    last_arrival_ns_ = frame->raw.host_timestamp_ns;
    map_device_time(*frame);
    {
      std::lock_guard lock(slots_mutex_);
      ++in_flight_;
    }
    ++frames_in_;
    rate_in_.tick(now_ns());
    const auto &g = frame->raw.geometry;
    frame->result = g.format ? decode_mosaic(*g.format, frame->raw.data, g.width, g.height, frame->mosaic)
                             : Status::error("frame without a pixel format");
    process(std::move(frame));
    frame.reset();
  }
}

void FramePipeline::process(std::shared_ptr<PipelineFrame> frame) {
  if (!frame->result.ok()) {
    pool_->submit(0, {}, [this, frame] { done_.push(frame); }); // keeps its place behind the frames in the pool
    return;
  }
  PipelineFrame &f = *frame;
  f.submitted = Clock::now();
  demosaicer_->submit(f.mosaic, f.raw.geometry.phase, f.planes, [this, frame = std::move(frame)](Status result) {
    frame->result = std::move(result);
    if (frame->result.ok() && (want_validity_ || want_sigma_))
      frame->result = add_confidence(*frame);
    record_processing(frame->submitted, frame->result.ok());
    done_.push(frame);
  });
}

// On the worker that finished the frame, so it counts in the frame's processing time.
Status FramePipeline::add_confidence(PipelineFrame &frame) const {
  const ConfidenceInputs in{&frame.mosaic, frame.raw.gain_db, frame.raw.geometry.format->bits};
  return compute_confidence(in, config_.confidence, confidence_calibration_, frame.planes, want_validity_,
                            want_sigma_);
}

void FramePipeline::record_processing(Clock::time_point submitted, bool ok) {
  // Completions come in submission order, so the completion frames_at_once_ before this one
  // is when a place in the pool freed up for it (PFADN: the previous frame, whose tiles held
  // every worker; classical: a worker); before that the frame only waited.
  const auto now = Clock::now();
  Clock::time_point start = submitted;
  {
    std::lock_guard lock(done_times_mutex_);
    if (done_times_.size() == frames_at_once_)
      start = std::max(start, done_times_.front());
    done_times_.push_back(now);
    if (done_times_.size() > frames_at_once_)
      done_times_.pop_front();
  }
  if (ok)
    processing_.add(std::uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(now - start).count()));
}

void FramePipeline::release_slot() {
  {
    std::lock_guard lock(slots_mutex_);
    --in_flight_;
  }
  slot_free_.notify_one();
}

void FramePipeline::publisher_loop() {
  for (;;) {
    publisher_heartbeat_ = now_ticks();
    auto frame = done_.pop(kPollInterval);
    if (!frame) {
      std::lock_guard lock(slots_mutex_);
      if (stopping_ && in_flight_ == 0)
        return;
      continue;
    }
    publish(*frame);
    frame->reset();
    release_slot();
  }
}

void fill_device_time(const DeviceClockReading &reading, v1::DeviceTime &out) {
  out.set_source(reading.ptp ? v1::DeviceTime::SOURCE_PTP : v1::DeviceTime::SOURCE_ARRIVAL_FIT);
  out.set_host_ns(std::uint64_t(std::max<std::int64_t>(0, reading.mapping.host_ns)));
  out.set_uncertainty_ns(std::uint64_t(std::max<std::int64_t>(0, reading.mapping.uncertainty_ns)));
  out.set_drift_ppm(reading.mapping.drift_ppm);
  out.set_resets(reading.resets);
  out.set_frames(std::uint32_t(reading.mapping.pairs));
}

// Every frame taken in, in camera order (skipped ones are not seen: the fit needs no more).
// A camera without timestamps (0) gets no mapping.
void FramePipeline::map_device_time(PipelineFrame &frame) {
  frame.device_time.reset();
  if (frame.raw.timestamp_ns != 0 && frame.raw.host_timestamp_ns != 0) {
    // The fit runs on whatever the clock is, so that it holds when PTP is lost.
    device_clock_.observe(frame.raw.timestamp_ns, std::int64_t(frame.raw.host_timestamp_ns));
    const std::optional<camera::PtpReading> ptp = camera_.status().ptp;
    if (ptp && ptp->slave()) {
      camera::ClockMapping m;
      m.host_ns = std::int64_t(frame.raw.timestamp_ns) - ptp->to_realtime_ns;
      m.uncertainty_ns = ptp->offset_from_master_ns ? std::abs(*ptp->offset_from_master_ns) : 0;
      frame.device_time = DeviceClockReading{m, device_clock_.resets(), true};
    } else if (auto m = device_clock_.map(frame.raw.timestamp_ns)) {
      frame.device_time = DeviceClockReading{*m, device_clock_.resets()};
    }
  }
  std::lock_guard lock(device_clock_mutex_);
  device_clock_latest_ = frame.device_time;
}

v1::FrameHeader FramePipeline::header_for(const PipelineFrame &frame) const {
  const auto &raw = frame.raw;
  const auto &g = raw.geometry;
  const camera::CameraStatus cam = camera_.status();
  v1::FrameHeader h;
  if (cam.info) {
    // The publisher sets it again from the topic; snapshots carry this header as it is.
    h.set_camera_serial(cam.info->serial);
    h.set_camera_vendor(cam.info->vendor);
    h.set_camera_model(cam.info->model);
  }
  h.set_frame_id(raw.frame_id);
  h.set_timestamp_ns(raw.timestamp_ns);
  h.set_host_timestamp_ns(raw.host_timestamp_ns);
  if (frame.device_time)
    fill_device_time(*frame.device_time, *h.mutable_device_time());
  h.set_exposure_us(raw.exposure_us);
  h.set_gain_db(raw.gain_db);
  auto *roi = h.mutable_roi();
  roi->set_offset_x(std::uint32_t(g.offset_x));
  roi->set_offset_y(std::uint32_t(g.offset_y));
  roi->set_width(std::uint32_t(g.width));
  roi->set_height(std::uint32_t(g.height));
  roi->set_reverse_x(g.reverse_x);
  roi->set_reverse_y(g.reverse_y);
  auto *phase = h.mutable_mosaic_phase();
  phase->set_dx(g.phase.dx);
  phase->set_dy(g.phase.dy);
  phase->set_top_left(wire_angle(g.phase.filter_at(0, 0)));
  if (g.format) {
    h.set_pixel_format(std::string(g.format->name));
    h.set_pixel_bits(std::uint32_t(g.format->bits));
  }
  *h.mutable_demosaic() = demosaic_info_;
  fill_drops(cam.counters, *h.mutable_drops());
  return h;
}

void FramePipeline::publish(const std::shared_ptr<PipelineFrame> &frame) {
  if (!frame->result.ok()) {
    const auto n = ++processing_errors_;
    if (n == 1 || n % 100 == 0)
      log_warning("pipeline", "frame " + std::to_string(frame->raw.frame_id) + " not published (" +
                                  std::to_string(n) + " so far): " + frame->result.message());
    return;
  }
  publish::PublishedFrame out;
  out.header = header_for(*frame);
  out.source.planes = std::shared_ptr<const PolarPlanes>(frame, &frame->planes);
  out.source.raw = std::shared_ptr<const ImageF>(frame, &frame->mosaic);
  out.source.pixel_bits = frame->raw.geometry.format->bits;
  out.arrival = frame->arrival;
  if (auto s = publisher_.publish(out); !s.ok()) {
    const auto n = ++publish_errors_;
    if (n == 1 || n % 100 == 0)
      log_warning("publish", "frame " + std::to_string(frame->raw.frame_id) + " not published (" +
                                 std::to_string(n) + " so far): " + s.message());
  } else {
    ++frames_out_;
    rate_out_.tick(now_ns());
    latency_.add(std::uint64_t(
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - frame->arrival).count()));
    if (observer_)
      observer_->frame_published(out.header, out.source);
  }

  std::vector<control::Completion<control::SnapshotFrame>> waiting;
  std::vector<std::shared_ptr<FrameWaiter>> waiters;
  {
    std::lock_guard lock(snapshot_mutex_);
    waiting.swap(snapshots_);
    waiters = waiters_;
  }
  for (const auto &w : waiters)
    if (w->offer(out.header, out.source)) {
      std::lock_guard lock(snapshot_mutex_);
      std::erase(waiters_, w);
    }
  for (auto &done : waiting) {
    if (done.expired())
      continue;
    control::SnapshotFrame snap;
    snap.header = out.header;
    snap.source = out.source;
    done(std::move(snap));
    ++snapshots_served_;
  }
}

void FramePipeline::request_snapshot(control::Completion<control::SnapshotFrame> done) {
  std::lock_guard lock(snapshot_mutex_);
  // The control server bounds pending snapshots; expired ones are dropped here.
  std::erase_if(snapshots_, [](const auto &s) { return s.expired(); });
  snapshots_.push_back(std::move(done));
}

void FramePipeline::wait_for_frame(std::shared_ptr<FrameWaiter> waiter) {
  std::lock_guard lock(snapshot_mutex_);
  std::erase_if(waiters_, [](const auto &w) { return w->finished(); });
  waiters_.push_back(std::move(waiter));
}

void FramePipeline::fill_drops(const camera::CameraCounters &counters, v1::DropCounters &drops) const {
  camera::fill_camera_drops(counters, drops);
  drops.set_processing_errors(processing_errors_.load());
  std::uint64_t skipped = frames_skipped_.load();
  if (overload_ == OverloadPolicy::Latest) {
    skipped += drops.queue_full();
    drops.set_queue_full(0);
  }
  drops.set_skipped_frames(skipped);
}

PipelineStatus FramePipeline::status() const {
  PipelineStatus s;
  s.frames_in = frames_in_;
  s.frames_out = frames_out_;
  s.processing_errors = processing_errors_;
  s.publish_errors = publish_errors_;
  s.snapshots_served = snapshots_served_;
  s.frames_skipped = frames_skipped_;
  s.last_arrival_ns = last_arrival_ns_;
  s.overload = overload_;
  const auto now = now_ns();
  s.fps_in = rate_in_.rate(now);
  s.fps_out = rate_out_.rate(now);
  {
    std::lock_guard lock(slots_mutex_);
    s.in_flight = in_flight_;
  }
  s.max_in_flight = max_in_flight_;
  s.latency = latency_.summary();
  {
    std::lock_guard lock(device_clock_mutex_);
    s.device_clock = device_clock_latest_;
  }
  s.processing = processing_.summary();
  s.demosaic = demosaic_info_;
  return s;
}

bool FramePipeline::healthy(Clock::duration max_silence) const {
  const auto now = now_ticks();
  return now - intake_heartbeat_.load() < max_silence.count() && now - publisher_heartbeat_.load() < max_silence.count();
}

} // namespace polar
