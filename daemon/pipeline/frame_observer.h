#pragma once
// Something besides the publisher that looks at the frames polard publishes: the web view
// (daemon/web/view_tap.h) takes its pictures and snapshots from here.
//
// FramePipeline calls frame_published() on its publisher thread right after each frame was
// handed to the publisher (not for frames that failed). It must return quickly: copy or
// downscale what it needs and hand it to its own thread. It must not keep `source`'s
// pointers after returning (they hold the pipeline's recycled frame storage, so keeping
// them would stall the camera), wait on I/O, or take a lock that a slow client can hold.
#include "polar/v1/frame.pb.h"
#include "publish/plane_encoding.h"

namespace polar {

class FrameObserver {
public:
  virtual ~FrameObserver() = default;
  // `header` is the header published on <serial>/polar (sequence, drops and all).
  virtual void frame_published(const v1::FrameHeader &header, const publish::PlaneSource &source) = 0;
};

} // namespace polar
