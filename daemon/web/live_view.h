#pragma once
// The live page and what it reads (docs/web.md): "/" and "/assets/..." (the page, its
// script and style, compiled into polard as a GResource), "/stream.mjpg?view=V" (a
// multipart/x-mixed-replace JPEG stream of one view, per viewer at most [http] view_fps and
// only when it took the previous picture; a viewer that takes nothing for stall_timeout_s
// is disconnected), "/api/status" (the StatusReply as JSON), "/api/pixel?x=&y=" (S0, AoLP,
// DoLP of the latest frame at a full-resolution pixel) and "/snapshot.zip" (the files
// polarctl snapshot writes, of the next frame).
#include <memory>
#include <vector>

#include "config/daemon_config.h"
#include "pipeline/frame_observer.h"
#include "polar/v1/frame.pb.h"
#include "web/web_routes.h"
#include "web/web_source.h"

namespace polar::web {

class LiveView {
public:
  // Registers its paths on `routes`; routes and source must outlive it.
  // `snapshot_planes`: what /snapshot.zip holds (publish::snapshot_plane_kinds of polard's config).
  LiveView(WebRoutes &routes, WebSource &source, const HttpConfig &config, std::vector<v1::PlaneKind> snapshot_planes);
  ~LiveView(); // after the web thread stopped
  LiveView(const LiveView &) = delete;
  LiveView &operator=(const LiveView &) = delete;

  // Where the pipeline shows it every published frame (FramePipeline::set_observer).
  FrameObserver &frame_observer();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace polar::web
