#include "web/viewer_pacer.h"

namespace polar::web {

ViewerPacer::ViewerPacer(double max_fps, Clock::duration stall_timeout) : rate_(max_fps), stall_timeout_(stall_timeout) {}

ViewerPacer::Offer ViewerPacer::offer(Clock::time_point now) {
  if (!writing_ && !holding_ && rate_.ready(now))
    return Offer::Send;
  const bool replaced = holding_;
  holding_ = true;
  return replaced ? Offer::Replaced : Offer::Held;
}

void ViewerPacer::sent(Clock::time_point now) {
  writing_ = true;
  holding_ = false;
  sent_at_ = now;
  rate_.take(now);
}

void ViewerPacer::taken() { writing_ = false; }

bool ViewerPacer::due(Clock::time_point now) const { return holding_ && !writing_ && rate_.ready(now); }

bool ViewerPacer::stalled(Clock::time_point now) const { return writing_ && now - sent_at_ > stall_timeout_; }

} // namespace polar::web
