#pragma once
// How a control request is answered: a Completion<T> that the handler calls once with
// the reply T or a ControlError, at once or later from any thread.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "publish/plane_encoding.h"

namespace polar::control {

// A failed request: the Error a client receives.
struct ControlError {
  v1::ErrorCode code = v1::ERROR_CODE_INTERNAL;
  std::string message; // names the bad field/value and what is accepted
  std::string field;   // request field, feature name or config key, if any
};

template <typename T> using ControlResult = std::variant<T, ControlError>;

// What the daemon hands over for a snapshot: the next complete full-resolution frame.
// The completion encodes the requested planes (RAW as U16 sensor codes, the others F32,
// without copies) and fills header.planes and header.decimation; the server fills
// header.sequence (snapshots served, 1, 2, ...).
struct SnapshotFrame {
  v1::FrameHeader header;      // as for publishing: identity, ids, timestamps, roi, phase, ...
  publish::PlaneSource source; // raw must be set when RAW is requested (it is by default)
};

class ReplyMailbox;

// The answer to one pending request. Move-only; call it once with the reply or an error
// (later calls are ignored). Destroying it unanswered answers INTERNAL, so a request can
// never be forgotten. Thread-safe: may be called from any thread, also from inside the
// handler call that received it, and also after the server is gone (then it does nothing).
template <typename T> class Completion {
public:
  Completion(Completion &&other) noexcept;
  Completion &operator=(Completion &&other) noexcept;
  Completion(const Completion &) = delete;
  Completion &operator=(const Completion &) = delete;
  ~Completion();

  void operator()(ControlResult<T> result);
  // True once answering is pointless: the deadline passed (the client got TIMEOUT) or the
  // server stopped. A handler that queues completions (snapshots) may drop expired ones.
  bool expired() const;
  std::chrono::steady_clock::time_point deadline() const { return deadline_; }
  // The planes a snapshot asked for, validated, in order (empty for other requests).
  const std::vector<v1::PlaneKind> &snapshot_planes() const { return snapshot_planes_; }

private:
  friend class ControlServer; // the only one that creates them
  Completion(std::shared_ptr<ReplyMailbox> mailbox, std::uint64_t token,
             std::chrono::steady_clock::time_point deadline, std::vector<v1::PlaneKind> snapshot_planes = {});

  std::shared_ptr<ReplyMailbox> mailbox_; // null once answered or moved from
  std::uint64_t token_ = 0;
  std::chrono::steady_clock::time_point deadline_;
  std::vector<v1::PlaneKind> snapshot_planes_;
};

extern template class Completion<v1::GetFeatureReply>;
extern template class Completion<v1::SetFeatureReply>;
extern template class Completion<v1::ReloadConfigReply>;
extern template class Completion<v1::StartRecordingReply>;
extern template class Completion<v1::StopRecordingReply>;
extern template class Completion<SnapshotFrame>;

} // namespace polar::control
