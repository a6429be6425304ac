#include "trigger_scheduler.h"

#include <algorithm>
#include <arv.h>
#include <cstdio>
#include <poll.h>
#include <pthread.h>

#include "register_map.h"

namespace polar::fake_camera {
namespace {

// How often the registers are looked at: in trigger mode every 0.5 ms (a TriggerSoftware's
// latency); otherwise every 1 ms, for PtpEnable and the latched PTP values (half the wakeups
// for every free-running camera).
constexpr std::int64_t kTickNs = 500'000, kIdleTickNs = 1'000'000;
// ArvGvFakeCamera's trigger-mode tick: a fired frame leaves within 5 ms. Its thread polls
// with millisecond timeouts, so a faster tick spins: 1 kHz cost half a core per camera,
// which tests running three cameras on a 2-core machine cannot afford.
constexpr double kTriggerTickHz = 200;
constexpr std::uint32_t kMaxTriggerDelayUs = 10'000'000; // the XML's TriggerDelay maximum

} // namespace

Result<std::unique_ptr<TriggerScheduler>> TriggerScheduler::start(ArvFakeCamera *camera,
                                                                  const FakeCameraOptions &options, PtpClock &clock) {
  auto line = TriggerLineSignals::install();
  if (!line)
    return line.status();
  std::unique_ptr<TriggerScheduler> self(new TriggerScheduler(camera, options, clock, std::move(*line)));
  arv_fake_camera_set_trigger_frequency(camera, kTriggerTickHz);
  self->write(reg::kAravisTriggerSource, 1);
  self->write(reg::kAravisTriggerSoftware, 0);
  self->update_ptp(host_realtime_ns());
  self->thread_ = std::thread([s = self.get()] { s->run(); });
  return self;
}

TriggerScheduler::TriggerScheduler(ArvFakeCamera *camera, const FakeCameraOptions &options, PtpClock &clock,
                                   std::unique_ptr<TriggerLineSignals> line)
    : camera_(camera), options_(options), clock_(clock), line_(std::move(line)) {}

TriggerScheduler::~TriggerScheduler() { stop(); }

void TriggerScheduler::stop() {
  stop_.store(true);
  if (thread_.joinable())
    thread_.join();
}

std::uint32_t TriggerScheduler::read(std::uint32_t address) const {
  guint32 value = 0;
  arv_fake_camera_read_register(camera_, address, &value);
  return value;
}

void TriggerScheduler::write(std::uint32_t address, std::uint32_t value) {
  arv_fake_camera_write_register(camera_, address, value);
}

TriggerStats TriggerScheduler::stats() const {
  return {accepted_.load(), rejected_.load(), overlapped_.load()};
}

void TriggerScheduler::run() {
  ::pthread_setname_np(::pthread_self(), "polar-fake-trig");
  while (!stop_.load()) {
    // Sleep a tick, less when a scheduled frame is due sooner; a line edge wakes at once.
    std::int64_t wait_ns = mode_on_ ? kTickNs : kIdleTickNs;
    if (scheduled_)
      wait_ns = std::clamp<std::int64_t>(scheduled_->fire_ns - host_realtime_ns(), 0, kTickNs);
    pollfd p{line_->wake_fd(), POLLIN, 0};
    const timespec timeout{0, long(wait_ns)};
    ::ppoll(&p, 1, &timeout, nullptr);
    tick();
  }
}

void TriggerScheduler::tick() {
  const std::int64_t now = host_realtime_ns();
  mode_on_ = read(reg::kTriggerMode) == 1;
  acquiring_ = read(reg::kAcquisition) != 0;
  // ArvGvFakeCamera only sends triggered frames with its own source register at "software".
  if (read(reg::kAravisTriggerSource) != 1)
    write(reg::kAravisTriggerSource, 1);

  if (read(reg::kTriggerSoftware) != 0) {
    write(reg::kTriggerSoftware, 0);
    trigger(true, Edge::Rising, now);
  }
  for (const LineEdge &e : line_->take())
    trigger(false, e.edge, e.host_ns);

  if (scheduled_) {
    if (!mode_on_ || !acquiring_)
      scheduled_.reset(); // TriggerMode Off or AcquisitionStop during the exposure: no frame
    else if (host_realtime_ns() >= scheduled_->fire_ns)
      fire();
  }
  if (!acquiring_ && fired_.load(std::memory_order_acquire) != kNone)
    cancel_fired(); // ArvGvFakeCamera would send it at the next AcquisitionStart

  update_ptp(now);
}

void TriggerScheduler::trigger(bool software, Edge edge, std::int64_t host_ns) {
  const std::uint32_t source = read(reg::kTriggerSource);
  const bool falling = read(reg::kTriggerActivation) == reg::kTriggerActivationFalling;
  const bool selected = software ? source == reg::kTriggerSourceSoftware
                                 : source == std::uint32_t(options_.trigger_line) && falling == (edge == Edge::Falling);
  if (!mode_on_ || !acquiring_ || !selected) {
    rejected_.fetch_add(1);
    return;
  }
  if (scheduled_ || fired_.load(std::memory_order_acquire) != kNone) {
    overlapped_.fetch_add(1); // during the previous frame's exposure or readout
    return;
  }
  accepted_.fetch_add(1);
  const std::int64_t delay_ns = std::int64_t(std::min(read(reg::kTriggerDelayUs), kMaxTriggerDelayUs)) * 1000;
  const std::int64_t exposure_ns = std::int64_t(read(reg::kExposureUs)) * 1000;
  scheduled_ = Scheduled{host_ns + delay_ns, host_ns + delay_ns + exposure_ns};
}

void TriggerScheduler::fire() {
  fired_.store(scheduled_->exposure_start_ns, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release); // the exposure start before 0x30c = 1
  write(reg::kAravisTriggerSoftware, 1);
  scheduled_.reset();
}

void TriggerScheduler::cancel_fired() {
  // Whichever of this and the fill callback takes the frame owns it; if the camera thread
  // took 0x30c first, the frame goes out (with the fill-time timestamp if we won here).
  write(reg::kAravisTriggerSoftware, 0);
  fired_.exchange(kNone, std::memory_order_acq_rel);
}

std::optional<std::int64_t> TriggerScheduler::take_fired(bool trigger_mode_on) {
  std::atomic_thread_fence(std::memory_order_acquire); // after the camera thread saw 0x30c = 1
  if (fired_.load(std::memory_order_acquire) == kNone)
    return std::nullopt;
  if (!trigger_mode_on)
    write(reg::kAravisTriggerSoftware, 0); // before the frame is released, so a new 1 is never overwritten
  const std::int64_t exposure_start = fired_.exchange(kNone, std::memory_order_acq_rel);
  if (!trigger_mode_on || exposure_start == kNone)
    return std::nullopt;
  return exposure_start;
}

void TriggerScheduler::update_ptp(std::int64_t host_ns) {
  clock_.set_enabled(read(reg::kPtpEnable) != 0, host_ns);
  if (read(reg::kPtpDataSetLatch) != 0)
    write(reg::kPtpDataSetLatch, 0);
  const PtpClock::Reading r = clock_.read(host_ns);
  write(reg::kPtpStatus, std::uint32_t(r.status));
  write(reg::kPtpOffsetFromMasterNs, std::uint32_t(r.offset_from_master_ns));
  if (r.status != printed_status_) {
    // Tests and people follow the clock from these lines; leaving Slave or Master the clock
    // free-runs from where it was, given as the start-up line's relation.
    const bool free_running = r.status != PtpStatus::Slave && r.status != PtpStatus::Master;
    std::printf("polar-fake-camera: PTP status %s at host CLOCK_REALTIME %lld ns%s%s\n", ptp_status_name(r.status),
                static_cast<long long>(host_ns), free_running ? "; " : "",
                free_running ? clock_.describe_free_running().c_str() : "");
    std::fflush(stdout);
    printed_status_ = r.status;
  }
}

} // namespace polar::fake_camera
