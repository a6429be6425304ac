#include "camera/camera_worker.h"

#include <pthread.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "camera/aravis_camera.h"
#include "camera/camera_runner.h"
#include "camera/frame_ring.h"
#include "camera/worker_channel.h"
#include "camera/worker_messages.h"

namespace polar::camera {
namespace {

using Clock = std::chrono::steady_clock;

// The worker's end of the socket: sends from several threads, one datagram each.
class Channel {
public:
  explicit Channel(int fd) : fd_(fd) {}
  void send(const std::string &bytes, int fd = -1) {
    std::lock_guard lock(mutex_);
    if (!broken_ && !send_datagram(fd_, bytes, fd).ok())
      broken_ = true; // the parent is gone: the receive loop sees it and ends the worker
  }
  int fd() const { return fd_; }

private:
  const int fd_;
  std::mutex mutex_;
  bool broken_ = false;
};

// Slots of the current ring and which of them the parent still holds.
class Slots {
public:
  explicit Slots(int count) : count_(std::uint32_t(std::max(1, std::min(count, int(kMaxWorkerRingSlots))))) {}
  // A slot for `bytes` bytes: a new ring (announced on `channel`) when the current one is
  // too small; nullopt when every slot is held by the parent (the frame is dropped).
  std::optional<std::pair<std::uint32_t, std::span<std::uint8_t>>> acquire(std::uint64_t bytes, Channel &channel,
                                                                          const LogFn &log) {
    std::lock_guard lock(mutex_);
    if (!ring_ || ring_->slot_bytes() < bytes) {
      Result<FrameRingWriter> ring = FrameRingWriter::create(count_, bytes);
      if (!ring) {
        log(LogLevel::Error, ring.message());
        return std::nullopt;
      }
      ring_.emplace(std::move(*ring));
      held_.assign(count_, false);
      ++ring_id_;
      channel.send(encode_ring({ring_id_, count_, bytes}), ring_->fd());
    }
    for (std::uint32_t i = 0; i < count_; ++i)
      if (!held_[i]) {
        held_[i] = true;
        return std::pair{i, ring_->slot(i)};
      }
    return std::nullopt;
  }
  std::uint64_t ring_id() {
    std::lock_guard lock(mutex_);
    return ring_id_;
  }
  void release(std::uint64_t ring, std::uint32_t slot) {
    std::lock_guard lock(mutex_);
    if (ring == ring_id_ && slot < held_.size())
      held_[slot] = false;
  }

private:
  const std::uint32_t count_;
  std::mutex mutex_;
  std::optional<FrameRingWriter> ring_;
  std::vector<bool> held_;
  std::uint64_t ring_id_ = 0;
};

void forward_frames(CameraRunner &runner, Channel &channel, Slots &slots, const std::atomic<bool> &stop,
                    const LogFn &log) {
  pthread_setname_np(pthread_self(), "polar-worker-tx");
  RawFrame frame;
  std::uint64_t no_slot = 0;
  auto last_status = Clock::now() - std::chrono::seconds(1);
  while (!stop.load()) {
    if (runner.next_frame(frame, std::chrono::milliseconds(100))) {
      if (auto slot = slots.acquire(frame.data.size(), channel, log)) {
        std::memcpy(slot->second.data(), frame.data.data(), frame.data.size());
        WorkerFrame f;
        f.ring = slots.ring_id();
        f.slot = slot->first;
        f.bytes = frame.data.size();
        f.frame_id = frame.frame_id;
        f.session = frame.session;
        f.timestamp_ns = frame.timestamp_ns;
        f.host_timestamp_ns = frame.host_timestamp_ns;
        f.geometry = frame.geometry;
        f.exposure_us = frame.exposure_us;
        f.gain_db = frame.gain_db;
        channel.send(encode_frame(f));
      } else {
        ++no_slot; // the parent holds every slot: drop, as a full queue would
      }
    }
    if (Clock::now() - last_status >= std::chrono::milliseconds(200)) {
      last_status = Clock::now();
      CameraStatus st = runner.status();
      st.counters.frames_dropped += no_slot;
      channel.send(encode_status(st));
    }
  }
}

// A worker that dies in Aravis (an abort, a fault) first gives the camera's control back,
// so that the next worker can take it at once instead of after the camera's heartbeat
// timeout; then it dies of the same signal (SA_RESETHAND restored the default action; the
// signal raised here is delivered when the handler returns), which polard reports.
void on_fatal_signal(int signal) {
  const int saved_errno = errno;
  send_control_release();
  ::raise(signal);
  errno = saved_errno;
}

void give_control_back_on_fatal_signals() {
  enable_control_release_on_crash();
  struct sigaction action {};
  action.sa_handler = &on_fatal_signal;
  action.sa_flags = SA_RESETHAND;
  sigemptyset(&action.sa_mask);
  for (int signal : {SIGABRT, SIGSEGV, SIGBUS, SIGTRAP, SIGILL, SIGFPE})
    ::sigaction(signal, &action, nullptr);
}

FeatureResult<NamedFeatureValues> as_named(const std::string &name, const FeatureResult<FeatureValue> &r) {
  if (is_error(r))
    return error_of(r);
  return NamedFeatureValues{{name, value_of(r)}};
}

} // namespace

int run_camera_worker(int socket_fd) {
  // The daemon blocks its signals for its signal thread; a worker takes the defaults, and
  // dies with its parent.
  sigset_t none;
  sigemptyset(&none);
  pthread_sigmask(SIG_SETMASK, &none, nullptr);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  // Started through /proc/self/exe, the process would be called "exe" in ps and top.
  ::prctl(PR_SET_NAME, "polard-camera", 0, 0, 0);
  ::signal(SIGPIPE, SIG_IGN);
  give_control_back_on_fatal_signals();

  Channel channel(socket_fd);
  Datagram d;
  std::string why;
  std::optional<WorkerStartOptions> start;
  if (receive_datagram(socket_fd, d, std::chrono::seconds(30), kMaxWorkerMessageBytes, why) ==
      ReceiveOutcome::Message) {
    Result<ParentMessage> m = decode_parent_message(d.bytes);
    if (m && std::holds_alternative<WorkerStartOptions>(*m))
      start = std::get<WorkerStartOptions>(std::move(*m));
  }
  if (!start)
    return 2;

  const LogFn log = [&channel](LogLevel level, const std::string &text) { channel.send(encode_log(level, text)); };
  SupervisorOptions options = start->options;
  options.log = log;
  options.on_state_change = [&channel](CameraState from, CameraState to, std::string_view reason) {
    channel.send(encode_state_change(from, to, reason));
  };
  CameraRunner runner(start->camera, options);
  Slots slots(start->ring_slots);
  std::atomic<bool> stop{false};
  runner.start();
  std::thread sender([&] { forward_frames(runner, channel, slots, stop, log); });

  for (;;) {
    const ReceiveOutcome outcome =
        receive_datagram(socket_fd, d, std::chrono::milliseconds(500), kMaxWorkerMessageBytes, why);
    if (outcome == ReceiveOutcome::Closed)
      break;
    if (outcome != ReceiveOutcome::Message)
      continue;
    Result<ParentMessage> m = decode_parent_message(d.bytes);
    if (!m) {
      log(LogLevel::Error, m.message());
      continue;
    }
    if (std::holds_alternative<WorkerStop>(*m))
      break;
    if (const auto *r = std::get_if<WorkerRelease>(&*m)) {
      slots.release(r->ring, r->slot);
    } else if (auto *c = std::get_if<WorkerReconfigure>(&*m)) {
      runner.reconfigure(std::move(c->camera));
    } else if (auto *q = std::get_if<WorkerFeatureRequest>(&*m)) {
      const std::uint64_t id = q->id;
      if (!q->get_names.empty())
        runner.get_features(std::move(q->get_names), [&channel, id](FeatureResult<NamedFeatureValues> r) {
          channel.send(encode_reply(id, r));
        });
      else
        runner.set_feature(q->set_name, std::move(q->set_value),
                           [&channel, id, name = q->set_name](FeatureResult<FeatureValue> r) {
                             channel.send(encode_reply(id, as_named(name, r)));
                           });
    }
  }
  stop = true;
  sender.join();
  runner.stop();
  return 0;
}

} // namespace polar::camera
