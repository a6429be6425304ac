#pragma once
// The web view's FrameObserver (pipeline/frame_observer.h): what the live view shows and
// downloads, taken from the published frames without slowing the publisher.
//
// Only while someone wants pictures (viewers of a view, a pending /api/pixel) and at most
// [http] view_fps overall (web/rate_gate.h), the publisher thread hands the frame (a
// reference: header and plane pointers, no copy) to the encoder thread ("polar-http-enc"),
// unless that is still busy with the previous one (then the frame is passed over: at most
// one frame waits or is being shown). The encoder downscales the planes ([http]
// view_downscale; publish::downscale_planes) into a ViewFrame, lets go of the frame,
// encodes the JPEG of each view that has viewers, once per picture, shared by all its
// viewers (HttpCounters::pictures_encoded), and gives it to the sink.
//
// A snapshot (/snapshot.zip) takes a reference to the next frame in the same way; the
// snapshot thread ("polar-http-zip") copies its full-resolution planes and raw sensor
// codes (and the confidence planes polard computes: the snapshot plane kinds it was given,
// publish::snapshot_plane_kinds), lets go, and makes the files of polarctl snapshot
// (views/snapshot_files.h) and their zip. One snapshot at a time; a second request while one is pending or being made
// is refused (busy). So the tap holds at most two of the pipeline's frames, each briefly,
// and the publisher thread never copies or downscales (pipeline/frame_observer.h).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "config/daemon_config.h"
#include "core/polar_planes.h"
#include "pipeline/frame_observer.h"
#include "publish/plane_encoding.h"
#include "polar/v1/frame.pb.h"
#include "views/snapshot_files.h"
#include "views/view_pictures.h"
#include "web/http_counters.h"
#include "web/rate_gate.h"

namespace polar::web {

// One frame as the live view shows it and reads pixels from.
struct ViewFrame {
  v1::FrameHeader header;   // as published
  PolarPlanes planes;       // downscaled by `factor` (1: a copy): s0, aolp, dolp (and s1, s2 when factor > 1)
  int factor = 1;           // full-resolution pixel (x, y) is planes' (x / factor, y / factor)
  int full_width = 0, full_height = 0;
  std::chrono::steady_clock::time_point made;
};

// One encoded picture of one view, shared by every viewer of that view.
struct ViewPicture {
  views::View view = views::View::Composite;
  std::uint64_t frame_id = 0;
  std::shared_ptr<const std::vector<std::uint8_t>> jpeg;
};

struct SnapshotOutcome {
  enum class Kind { Made, NoFrame, Failed } kind = Kind::Failed;
  std::string file_name;           // Made: "polard-<serial>-<frame_id>.zip"
  std::vector<std::uint8_t> zip;   // Made
  std::string error;               // NoFrame, Failed: what happened
};

// The view resolution's factor for a frame `width` pixels wide: `configured` (1, 2, 4, 8)
// as it is, 0 the smallest of them giving a width of at most 1280.
int view_downscale_for(int configured, int width);

// ViewFrame of `planes` (at full resolution) by `factor` (1, 2, 4 or 8).
Result<ViewFrame> make_view_frame(const v1::FrameHeader &header, const PolarPlanes &planes, int factor);
// The same into `out`, reusing its planes' storage.
Status fill_view_frame(const v1::FrameHeader &header, const PolarPlanes &planes, int factor, ViewFrame &out);

class ViewTap final : public FrameObserver {
public:
  using Clock = std::chrono::steady_clock;
  // Runs on the encoder thread; must not block.
  using PictureSink = std::function<void(std::shared_ptr<const ViewPicture>)>;
  // The next ViewFrame, or null when none came before the deadline. On the encoder thread.
  using FrameDone = std::function<void(std::shared_ptr<const ViewFrame>)>;
  // On the snapshot thread.
  using SnapshotDone = std::function<void(SnapshotOutcome)>;

  static constexpr std::size_t kMaxFrameRequests = 32;

  // `snapshot_planes`: what /snapshot.zip holds of each frame (publish::snapshot_plane_kinds);
  // a kind the frame lacks is left out.
  ViewTap(const HttpConfig &config, HttpCounters &counters, PictureSink sink,
          std::vector<v1::PlaneKind> snapshot_planes = publish::snapshot_plane_kinds(DaemonConfig{}));
  ~ViewTap() override; // answers what is pending (null frame, NoFrame), joins its threads
  ViewTap(const ViewTap &) = delete;
  ViewTap &operator=(const ViewTap &) = delete;

  // FrameObserver (publisher thread).
  void frame_published(const v1::FrameHeader &header, const publish::PlaneSource &source) override;

  // Pictures of a view are encoded only while it has viewers. Any thread.
  void add_viewer(views::View view);
  void remove_viewer(views::View view);

  // The newest ViewFrame (null before the first). Any thread.
  std::shared_ptr<const ViewFrame> latest() const;
  // Asks for the next ViewFrame, also with no viewers. False (and `done` not called) when
  // kMaxFrameRequests are pending.
  bool request_frame(Clock::time_point deadline, FrameDone done);
  // Asks for a snapshot of the next frame; NoFrame if none is published before the
  // deadline. False (and `done` not called) while another snapshot is pending or made.
  bool request_snapshot(Clock::time_point deadline, SnapshotDone done);

private:
  struct FrameRequest {
    Clock::time_point deadline;
    FrameDone done;
  };
  // A published frame, held by reference until the tap's own thread has taken what it needs.
  struct PendingFrame {
    v1::FrameHeader header;
    publish::PlaneSource source;
  };
  // Encoder thread: a ViewFrame to fill, from spares_ when one is free.
  std::shared_ptr<ViewFrame> spare_view_frame();
  void encoder_loop();
  void snapshot_loop();
  void capture_snapshot(const v1::FrameHeader &header, const publish::PlaneSource &source);

  const HttpConfig config_;
  const std::vector<v1::PlaneKind> snapshot_planes_;
  HttpCounters &counters_;
  PictureSink sink_;
  RateGate rate_;                          // publisher thread only
  std::atomic<int> viewers_[views::kAllViews.size()] = {};
  std::atomic<int> total_viewers_{0};
  std::atomic<bool> frame_wanted_{false};  // frame requests pending
  std::atomic<bool> encoder_busy_{false};  // a ViewFrame waits or is being encoded

  mutable std::mutex mutex_;
  std::condition_variable wake_encoder_;
  std::optional<PendingFrame> waiting_;       // for the encoder
  // Encoder thread only. Frames out there at once: latest_, the one in encoding, a few
  // answering /api/pixel; beyond kSpareViewFrames a frame is allocated and freed.
  static constexpr std::size_t kSpareViewFrames = 3;
  std::vector<std::shared_ptr<ViewFrame>> spares_;
  std::shared_ptr<const ViewFrame> latest_;
  std::vector<FrameRequest> frame_requests_;
  bool stopping_ = false;

  enum class SnapshotState { Idle, Waiting, Captured, Making };
  std::atomic<bool> snapshot_wanted_{false};
  std::mutex snapshot_mutex_;
  std::condition_variable wake_snapshot_;
  SnapshotState snapshot_state_ = SnapshotState::Idle;
  Clock::time_point snapshot_deadline_{};
  SnapshotDone snapshot_done_;
  std::optional<PendingFrame> snapshot_frame_; // Captured: the frame to copy
  bool snapshot_stopping_ = false;

  std::thread encoder_, snapshotter_;
};

} // namespace polar::web
