#pragma once
// A wait for a published frame chosen by the waiter, not simply the next one (a trigger's
// frame: the first that arrived after the trigger fired, control.proto TriggerRequest).
#include "polar/v1/frame.pb.h"
#include "publish/plane_encoding.h"

namespace polar {

class FrameWaiter {
public:
  virtual ~FrameWaiter() = default;
  // Called on the publisher thread for each published frame, until it returns true (the
  // waiter is done: answered, failed or expired) and is let go.
  virtual bool offer(const v1::FrameHeader &header, const publish::PlaneSource &source) = 0;
  // Done without a frame (failed, or its client's deadline passed): let go at the next
  // wait_for_frame() too, so waits that never see a frame do not pile up.
  virtual bool finished() const = 0;
};

} // namespace polar
