#include "camera/camera_state.h"

namespace polar::camera {
namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int index_of(CameraState s) { return static_cast<int>(s); }

} // namespace

std::string_view camera_state_name(CameraState state) {
  switch (state) {
  case CameraState::Idle:
    return "Idle";
  case CameraState::Opened:
    return "Opened";
  case CameraState::Streaming:
    return "Streaming";
  case CameraState::Lost:
    return "Lost";
  case CameraState::Reopening:
    return "Reopening";
  }
  return "Invalid";
}

bool is_allowed_transition(CameraState from, CameraState to) {
  using S = CameraState;
  if (from == to)
    return false;
  if (to == S::Idle) // stop() is accepted from everywhere
    return true;
  switch (from) {
  case S::Idle:
    return to == S::Opened || to == S::Lost; // first open succeeded / failed
  case S::Opened:
    return to == S::Streaming || to == S::Lost;
  case S::Streaming:
    return to == S::Lost || to == S::Opened; // loss / stopped to reconfigure
  case S::Lost:
    return to == S::Reopening;
  case S::Reopening:
    return to == S::Opened || to == S::Lost;
  }
  return false;
}

CameraSession::CameraSession(Observer observer, LogFn log)
    : observer_(std::move(observer)), log_(log_or_default(std::move(log))), since_ns_(now_ns()) {
  entered_[index_of(CameraState::Idle)] = 1;
}

std::chrono::steady_clock::time_point CameraSession::since() const {
  return std::chrono::steady_clock::time_point(std::chrono::nanoseconds(since_ns_.load(std::memory_order_acquire)));
}

std::uint64_t CameraSession::entered(CameraState state) const {
  return entered_[index_of(state)].load(std::memory_order_relaxed);
}

Status CameraSession::transition(CameraState to, std::string_view reason) {
  const CameraState from = state();
  if (!is_allowed_transition(from, to)) {
    Status error = Status::error("illegal camera state transition " + std::string(camera_state_name(from)) + " -> " +
                                 std::string(camera_state_name(to)) + " (" + std::string(reason) + ")");
    log_(LogLevel::Error, error.message());
    return error;
  }
  since_ns_.store(now_ns(), std::memory_order_release);
  entered_[index_of(to)].fetch_add(1, std::memory_order_relaxed);
  state_.store(to, std::memory_order_release);
  if (observer_)
    observer_(from, to, reason);
  return {};
}

} // namespace polar::camera
