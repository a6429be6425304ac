#pragma once
// The messages of the camera worker protocol (proto/polar/v1/camera_worker.proto, private)
// as checked C++ values, and the checks the parent runs on everything the worker sends.
// The worker runs Aravis on the network and may be subverted by what arrives there, so
// every message from it is hostile input: decode_worker_message() is a pure function over
// bytes (fuzzed: fuzz/camera_worker_message_fuzz.cpp) that refuses anything malformed,
// out of range or inconsistent; FrameAcceptor adds the checks that need the history of a
// session (ring and slot, frame id monotonic, never twice). Every refusal names the field,
// the value and what is accepted.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "camera/camera_features.h"
#include "camera/camera_options.h"
#include "camera/feature_requests.h"
#include "camera/frame_ids.h"
#include "camera/raw_frame.h"
#include "config/daemon_config.h"
#include "core/status.h"

namespace polar::camera {

// The largest datagram either side sends or accepts (the pixels go through shared memory).
inline constexpr std::size_t kMaxWorkerMessageBytes = 64 * 1024;
// Longest log line / error message / string kept from the worker.
inline constexpr std::size_t kMaxWorkerTextBytes = 4096;
// Largest width or height a frame may announce (the largest polarization sensors are
// 2448x2048 and 4096x3000).
inline constexpr int kMaxWorkerFrameSide = 16384;
// Largest ring the parent maps: slots and bytes per slot. A slot bounds what one frame may
// make polard allocate (128 MiB: 5x a 4096x3000 16-bit frame); polard holds at most
// queue_capacity + 1 such frames.
inline constexpr std::uint32_t kMaxWorkerRingSlots = 64;
inline constexpr std::uint64_t kMaxWorkerSlotBytes = std::uint64_t(128) << 20;
// Largest camera session number a worker may report (it counts its opens from 1).
inline constexpr std::uint64_t kMaxWorkerSession = std::uint64_t(1) << 32;

// ------------------------------------------------------------ worker -> parent

struct WorkerFrame { // the pixels are in slot `slot` of ring `ring`
  std::uint64_t ring = 0;
  std::uint32_t slot = 0;
  std::uint64_t bytes = 0; // == image_bytes(geometry), checked by the decoder
  std::uint64_t frame_id = 0;
  std::uint64_t session = 0; // the worker's camera session
  std::uint64_t timestamp_ns = 0, host_timestamp_ns = 0;
  FrameGeometry geometry; // phase computed here from the region, never taken from the worker
  double exposure_us = 0.0, gain_db = 0.0;
};

struct WorkerRing { // a new shared-memory ring (its memfd comes with the datagram)
  std::uint64_t ring = 0;
  std::uint32_t slots = 0;
  std::uint64_t slot_bytes = 0;
};

struct WorkerStateChange {
  CameraState from = CameraState::Idle, to = CameraState::Idle;
  std::string reason;
};

struct WorkerStatus { // CameraStatus without state_seconds (the parent times its own state)
  CameraStatus status;
};

struct WorkerReply {
  std::uint64_t id = 0;
  FeatureResult<NamedFeatureValues> result;
};

struct WorkerLog {
  LogLevel level = LogLevel::Info;
  std::string text;
};

using WorkerMessage = std::variant<WorkerFrame, WorkerRing, WorkerStateChange, WorkerStatus, WorkerReply, WorkerLog>;

// Bytes of one datagram from the worker -> the message, or an error naming what is wrong:
// over kMaxWorkerMessageBytes, not a FromWorker message, no body, a state/level/error code
// out of range, text over kMaxWorkerTextBytes, a frame with an unknown pixel format, a
// width/height/offset out of range, an odd width or height (the mosaic is 2x2), frame id 0,
// a session of 0 or over kMaxWorkerSession,
// `bytes` other than image_bytes() of the geometry, a ring with 0 or too many slots or
// slots too small or too big.
Result<WorkerMessage> decode_worker_message(std::span<const std::uint8_t> bytes);

// What FrameAcceptor::accept() says of a frame.
struct FrameVerdict {
  enum Kind {
    Accepted,
    // The frame's id breaks the session's order (a forged or replayed stream packet, a
    // camera misbehaving): not published, counted as frames_rejected; the worker goes on.
    Refused,
    // The worker broke the protocol (no ring, another ring, slot out of range, more bytes
    // than a slot, an older session): it cannot be trusted any more and is restarted.
    ProtocolError,
  };
  Kind kind = Accepted;
  std::string message; // empty when accepted
};

// The checks of a frame against the current ring and the session's history. One per
// worker process: reset() when a worker starts (its sessions count from 1 again).
class FrameAcceptor {
public:
  void reset();
  void set_ring(const WorkerRing &ring) { ring_ = ring; }
  const std::optional<WorkerRing> &ring() const { return ring_; }
  // Whether `frame` may be copied out of its slot and published. ProtocolError: no ring
  // yet, a ring other than the current one, a slot out of range, more bytes than a slot
  // holds, a session older than the current one. Refused: a frame id that is not ahead of
  // the session's last accepted one (16-bit ids: ahead by 1..32767 modulo kFrameIdPeriod;
  // larger ids: greater), which includes the same id twice. An accepted frame becomes the
  // session's last; a frame of a newer session starts that session.
  FrameVerdict accept(const WorkerFrame &frame);
  // Whether the last accepted frame started a session.
  bool new_session() const { return new_session_; }

private:
  std::optional<WorkerRing> ring_;
  std::uint64_t session_ = 0;
  std::optional<std::uint64_t> last_id_;
  bool new_session_ = false;
};

// Why a worker's successful answer to a feature request does not answer it, or empty: it
// must carry one value per name asked, in order, each named as asked and of the type of
// that allow-listed feature (camera_features.h).
std::string reply_mismatch(const std::vector<std::string> &asked, const NamedFeatureValues &values);

// ------------------------------------------------------------ encoders (both sides)

std::string encode_frame(const WorkerFrame &frame);
std::string encode_ring(const WorkerRing &ring);
std::string encode_state_change(CameraState from, CameraState to, std::string_view reason);
std::string encode_status(const CameraStatus &status);
std::string encode_reply(std::uint64_t id, const FeatureResult<NamedFeatureValues> &result);
std::string encode_log(LogLevel level, std::string_view text);

// ------------------------------------------------------------ parent -> worker

struct WorkerStartOptions {
  CameraConfig camera;
  SupervisorOptions options; // queue, poll, backoff, teardown grace, pending requests
  int ring_slots = 4;
};
struct WorkerFeatureRequest {
  std::uint64_t id = 0;
  std::vector<std::string> get_names; // a get, or ...
  std::string set_name;               // ... a set
  FeatureValue set_value;
};
struct WorkerRelease {
  std::uint64_t ring = 0;
  std::uint32_t slot = 0;
};
struct WorkerReconfigure {
  CameraConfig camera;
};
struct WorkerStop {};
using ParentMessage = std::variant<WorkerStartOptions, WorkerFeatureRequest, WorkerRelease, WorkerReconfigure, WorkerStop>;

std::string encode_start(const CameraConfig &camera, const SupervisorOptions &options, int ring_slots);
std::string encode_request(const WorkerFeatureRequest &request);
std::string encode_release(std::uint64_t ring, std::uint32_t slot);
std::string encode_reconfigure(const CameraConfig &camera);
std::string encode_stop();
// The worker's decoder (it trusts its parent, but a malformed message is still an error).
Result<ParentMessage> decode_parent_message(std::span<const std::uint8_t> bytes);

} // namespace polar::camera
