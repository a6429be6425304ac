#pragma once
// A ZeroMQ SUB socket on one topic of polard's publish endpoint, yielding checked
// messages [topic][FrameHeader][plane]... (proto/README.md §1-2). With CURVE, a handshake
// polard refuses (key, mechanism) is reported at once (handshake_monitor.h), not as a timeout.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "curve_client.h"
#include "handshake_monitor.h"
#include "polar/v1/frame.pb.h"

namespace polarctl {

struct PublishedFrame {
  polar::v1::FrameHeader header;
  std::vector<zmq::message_t> planes; // one part per header.planes entry, sizes checked
};

class FrameSubscriber {
public:
  // Subscribes to exactly `topic` (e.g. "21345678/polar"); messages of longer topics that
  // share the prefix are skipped. `receive_hwm` bounds the frames queued here. `curve`:
  // the CURVE identity to present (copied), nullptr for the NULL mechanism.
  static polar::Result<std::unique_ptr<FrameSubscriber>> open(const std::string &endpoint, const std::string &topic,
                                                              int receive_hwm, const CurveClient *curve = nullptr);

  // The next message on the topic within `timeout`. Errors: timeout, interrupted (a
  // signal), a refused handshake (refusal_messages.h), or a message whose parts disagree
  // with its header (named in the message).
  polar::Result<PublishedFrame> next(std::chrono::milliseconds timeout);

  const std::string &endpoint() const { return endpoint_; }

private:
  FrameSubscriber(const std::string &endpoint, const std::string &topic);
  std::string endpoint_, topic_;
  std::optional<CurveClient> curve_;
  zmq::context_t context_{1};
  zmq::socket_t socket_;
  std::unique_ptr<HandshakeMonitor> monitor_; // after socket_: stopped before it closes
};

// Bytes per sample of a wire dtype; 0 for an unknown one.
std::size_t dtype_size(polar::v1::PlaneDtype dtype);

} // namespace polarctl
