#include "control/completion.h"

#include <exception>
#include <utility>

#include "control/reply_mailbox.h"

namespace polar::control {
namespace {

using Clock = std::chrono::steady_clock;

void fill_result(Outcome &o, v1::GetFeatureReply r, const std::vector<v1::PlaneKind> &) {
  *o.reply.mutable_get_feature() = std::move(r);
}
void fill_result(Outcome &o, v1::SetFeatureReply r, const std::vector<v1::PlaneKind> &) {
  *o.reply.mutable_set_feature() = std::move(r);
}
void fill_result(Outcome &o, v1::ReloadConfigReply r, const std::vector<v1::PlaneKind> &) {
  *o.reply.mutable_reload_config() = std::move(r);
}
void fill_result(Outcome &o, v1::StartRecordingReply r, const std::vector<v1::PlaneKind> &) {
  *o.reply.mutable_start_recording() = std::move(r);
}
void fill_result(Outcome &o, v1::StopRecordingReply r, const std::vector<v1::PlaneKind> &) {
  *o.reply.mutable_stop_recording() = std::move(r);
}
// Runs on the completing thread, so quantising RAW never holds up the server thread.
void fill_result(Outcome &o, SnapshotFrame frame, const std::vector<v1::PlaneKind> &kinds) {
  std::vector<publish::EncodedPlane> planes;
  for (auto kind : kinds) {
    auto plane = publish::encode_plane(frame.source, kind, kind == v1::PLANE_KIND_RAW ? PlaneDtype::U16 : PlaneDtype::F32);
    if (!plane) {
      // A confidence plane the config does not compute is the asker's to fix, not a fault.
      const bool confidence = kind == v1::PLANE_KIND_VALIDITY || kind == v1::PLANE_KIND_AOLP_SIGMA;
      auto *e = o.reply.mutable_error();
      e->set_code(confidence ? v1::ERROR_CODE_FAILED_PRECONDITION : v1::ERROR_CODE_INTERNAL);
      e->set_message("snapshot: " + plane.message());
      return;
    }
    planes.push_back(std::move(plane).value());
  }
  v1::FrameHeader *header = o.reply.mutable_snapshot()->mutable_header();
  *header = std::move(frame.header);
  header->set_decimation(1);
  header->clear_planes();
  for (const auto &p : planes)
    *header->add_planes() = p.descriptor;
  o.planes = std::move(planes);
}

void fill_error(Outcome &o, const ControlError &e) {
  auto *err = o.reply.mutable_error();
  err->set_code(e.code == v1::ERROR_CODE_UNSPECIFIED ? v1::ERROR_CODE_INTERNAL : e.code);
  err->set_message(e.message);
  err->set_field(e.field);
}

const ControlError kDropped{v1::ERROR_CODE_INTERNAL, "the daemon dropped the request without answering", {}};

} // namespace

template <typename T>
Completion<T>::Completion(std::shared_ptr<ReplyMailbox> mailbox, std::uint64_t token, Clock::time_point deadline,
                          std::vector<v1::PlaneKind> snapshot_planes)
    : mailbox_(std::move(mailbox)), token_(token), deadline_(deadline), snapshot_planes_(std::move(snapshot_planes)) {}

template <typename T>
Completion<T>::Completion(Completion &&other) noexcept
    : mailbox_(std::move(other.mailbox_)), token_(other.token_), deadline_(other.deadline_),
      snapshot_planes_(std::move(other.snapshot_planes_)) {}

template <typename T> Completion<T> &Completion<T>::operator=(Completion &&other) noexcept {
  if (this != &other) {
    if (mailbox_) // answer the request this one stood for before taking over another
      (*this)(kDropped);
    mailbox_ = std::move(other.mailbox_);
    token_ = other.token_;
    deadline_ = other.deadline_;
    snapshot_planes_ = std::move(other.snapshot_planes_);
  }
  return *this;
}

template <typename T> Completion<T>::~Completion() {
  if (mailbox_)
    (*this)(kDropped);
}

template <typename T> void Completion<T>::operator()(ControlResult<T> result) {
  std::shared_ptr<ReplyMailbox> mailbox = std::move(mailbox_);
  mailbox_.reset();
  if (!mailbox || mailbox->closed())
    return;
  Outcome outcome;
  outcome.token = token_;
  try {
    if (auto *e = std::get_if<ControlError>(&result))
      fill_error(outcome, *e);
    else
      fill_result(outcome, std::get<T>(std::move(result)), snapshot_planes_);
  } catch (const std::exception &e) { // e.g. bad_alloc while quantising a huge RAW plane
    outcome = Outcome{};
    outcome.token = token_;
    fill_error(outcome, ControlError{v1::ERROR_CODE_INTERNAL, std::string("cannot build the reply: ") + e.what(), {}});
  }
  mailbox->post(std::move(outcome));
}

template <typename T> bool Completion<T>::expired() const {
  return !mailbox_ || mailbox_->closed() || Clock::now() >= deadline_;
}

template class Completion<v1::GetFeatureReply>;
template class Completion<v1::SetFeatureReply>;
template class Completion<v1::ReloadConfigReply>;
template class Completion<v1::StartRecordingReply>;
template class Completion<v1::StopRecordingReply>;
template class Completion<SnapshotFrame>;

} // namespace polar::control
