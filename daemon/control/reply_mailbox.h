#pragma once
// The way an answered request travels from whichever thread completed it to the control
// server thread: completions post an Outcome, the server thread polls fd() and takes them.
#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <vector>

#include "control/event_fd.h"
#include "polar/v1/control.pb.h"
#include "publish/plane_encoding.h"

namespace polar::control {

// One answered request.
struct Outcome {
  std::uint64_t token = 0;         // the server's name for the pending request
  v1::Reply reply;                 // result set; request_id is filled in by the server
  std::vector<publish::EncodedPlane> planes; // a snapshot's planes, sent after the reply
};

// Thread-safe; shared by the server and every Completion it handed out, so that
// completions outliving the server find it closed instead of dangling.
class ReplyMailbox {
public:
  bool valid() const { return event_.valid(); } // false when the eventfd could not be made
  int fd() const { return event_.fd(); }        // readable when outcomes (or close) wait
  bool closed() const { return closed_.load(std::memory_order_acquire); }

  void post(Outcome outcome);
  std::deque<Outcome> take();
  // After close, posts are dropped: nothing is left to send them.
  void close();

private:
  EventFd event_;
  std::mutex mutex_;
  std::deque<Outcome> queue_;
  std::atomic<bool> closed_{false};
};

} // namespace polar::control
