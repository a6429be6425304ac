#pragma once
// Something besides the publisher that looks at the frames polard publishes: the web view
// (daemon/web/view_tap.h) takes its pictures and snapshots from here.
//
// FramePipeline calls frame_published() on its publisher thread right after each frame was
// handed to the publisher (not for frames that failed), before the frame's in-flight slot
// is freed. So it must return quickly: no copy, no downscale, no I/O, no lock that a slow
// client can hold. What it needs it takes by reference — `source`'s pointers may be kept
// and used on the observer's own thread — for as few frames at a time as it can (the web
// view: at most two) and let go of soon: a kept frame's storage is not recycled until
// then, so the pipeline allocates new storage in its place.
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
