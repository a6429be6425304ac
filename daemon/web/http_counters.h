#pragma once
// The web endpoint's counters (StatusReply.http, /metrics): written by the web server, the
// live view and the view tap on their threads, read by status from any thread.
#include <atomic>
#include <cstdint>

#include "polar/v1/control.pb.h"

namespace polar::web {

struct HttpCounters {
  std::atomic<std::uint32_t> viewers{0};
  std::atomic<std::uint64_t> viewers_total{0}, viewers_refused{0}, viewers_dropped_slow{0};
  std::atomic<std::uint64_t> requests{0}, requests_denied{0}, requests_rejected{0};
  std::atomic<std::uint64_t> pictures_encoded{0}, pictures_sent{0}, pictures_skipped{0};
  std::atomic<std::uint64_t> bytes_sent{0}, snapshots{0};

  // The counters only; endpoint, tls, token_required, max_viewers and view_fps are the
  // server's to fill.
  void fill(v1::HttpStats &stats) const {
    stats.set_viewers(viewers.load());
    stats.set_viewers_total(viewers_total.load());
    stats.set_viewers_refused(viewers_refused.load());
    stats.set_viewers_dropped_slow(viewers_dropped_slow.load());
    stats.set_requests(requests.load());
    stats.set_requests_denied(requests_denied.load());
    stats.set_requests_rejected(requests_rejected.load());
    stats.set_pictures_encoded(pictures_encoded.load());
    stats.set_pictures_sent(pictures_sent.load());
    stats.set_pictures_skipped(pictures_skipped.load());
    stats.set_bytes_sent(bytes_sent.load());
    stats.set_snapshots(snapshots.load());
  }
};

} // namespace polar::web
