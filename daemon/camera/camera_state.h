#pragma once
// The camera session state machine. One place decides which transitions are legal
// (is_allowed_transition); CameraSession::transition() is the only way the state
// changes, so no code path can e.g. start streaming a camera that was never opened.
//
//   from       to          when
//   Idle       Opened      the first open succeeded
//   Idle       Lost        the first open failed (camera absent at start)
//   Opened     Streaming   acquisition started
//   Opened     Lost        acquisition could not start
//   Streaming  Lost        loss detected (control lost, or no good frame for lost_after_s),
//                          or the config was reloaded
//   Streaming  Opened      stopped to change a geometry feature (then back to Streaming)
//   Lost       Reopening   the backoff delay passed
//   Reopening  Opened      found and configured again
//   Reopening  Lost        not found or refused (back off, retry)
//   any other  Idle        stop()
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "camera/camera_log.h"
#include "core/status.h"

namespace polar::camera {

enum class CameraState : std::uint8_t {
  Idle,      // no camera; before the first open and after stop()
  Opened,    // device open and configured, not acquiring
  Streaming, // acquiring; frames flow
  Lost,      // camera gone (or never found); waiting for the next attempt
  Reopening, // an attempt to find, open and configure the camera is running
};

inline constexpr int kCameraStateCount = 5;

std::string_view camera_state_name(CameraState state);
// The single table of legal transitions (self-transitions are never legal).
bool is_allowed_transition(CameraState from, CameraState to);

// Owned and mutated by one thread (the supervisor); state() may be read from any thread.
class CameraSession {
public:
  // Called after each accepted transition, on the mutating thread.
  using Observer = std::function<void(CameraState from, CameraState to, std::string_view reason)>;

  // Rejected transitions are logged (as errors) through `log`.
  explicit CameraSession(Observer observer = {}, LogFn log = {});

  CameraState state() const { return state_.load(std::memory_order_acquire); }
  // When the current state was entered.
  std::chrono::steady_clock::time_point since() const;
  // How often `state` has been entered (the initial Idle counts once).
  std::uint64_t entered(CameraState state) const;

  // Moves to `to`. An illegal transition changes nothing and returns an error naming both
  // states (a programming error in the caller, reported rather than asserted so a daemon
  // keeps running).
  Status transition(CameraState to, std::string_view reason);

private:
  Observer observer_;
  LogFn log_;
  std::atomic<CameraState> state_{CameraState::Idle};
  std::atomic<std::int64_t> since_ns_;
  std::atomic<std::uint64_t> entered_[kCameraStateCount] = {};
};

} // namespace polar::camera
