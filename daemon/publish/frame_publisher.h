#pragma once
// The ZeroMQ PUB side of polard: one socket bound on every [publish] endpoint, one message
// per frame and stream, multipart [topic][FrameHeader][plane]... (proto/README.md §1-3).
//
// Streams: "<serial>/polar" carries the configured planes in the configured dtype at full
// resolution; "<serial>/preview" (when preview_downscale is 2, 4 or 8) carries the same
// planes box-filtered (downscale_planes()), except RAW, which a box filter would mix across
// the four polarizer filters.
//
// Thread model: ZeroMQ sockets are not thread-safe. create() may run on any thread; after
// that publish() must be called from ONE thread at a time (the pipeline's publisher
// thread; hand the object over with a barrier such as a thread start or a mutex).
// counters(), endpoints(), topics() and start_ns() are safe from any thread.
//
// Sending never blocks: parts are sent with ZMQ_DONTWAIT. A PUB socket whose subscriber
// has SNDHWM messages queued drops further messages for that subscriber only (the others
// keep receiving); libzmq does not report those drops, receivers see them as sequence
// gaps. What the publisher can see — a message ZeroMQ refused, or a frame that could not
// be encoded — counts as publish_errors.
//
// CURVE (proto/README.md §5): with PublisherOptions::security the socket is a CURVE server
// in ZAP domain "polar-publish" before it binds (the authenticator must already serve ZAP
// in the same context). Its connections are tracked either way (publish/subscriber_tracker.h):
// subscribers() for status, disconnect_unauthorised() after a reload removed keys.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <zmq.hpp>

#include "config/daemon_config.h"
#include "core/status.h"
#include "polar/v1/frame.pb.h"
#include "publish/plane_encoding.h"
#include "publish/subscriber_tracker.h"
#include "security/curve_keys.h"
#include "security/zap_authenticator.h"

namespace polar::publish {

struct PublishSecurity {
  security::CurveKeyPair server;                       // the server's public and secret key
  security::ZapAuthenticator *authenticator = nullptr; // must outlive the publisher
};

struct PublisherOptions {
  // A message whose planes add up to more is refused (counted as a publish error): a
  // 2448x2048 frame with all six F32 planes is ~120 MB.
  std::size_t max_message_bytes = std::size_t(512) << 20;
  // Unset: the NULL mechanism (anyone who can connect receives every frame).
  std::optional<PublishSecurity> security;
};

// One frame to publish.
struct PublishedFrame {
  // Everything the pipeline knows (identity, ids, timestamps, settings, roi, phase,
  // demosaic, drops). The publisher overwrites camera_serial, sequence,
  // publisher_start_ns, decimation, planes and drops.publish_errors, and sets
  // processing_latency_ns when `arrival` is given.
  v1::FrameHeader header;
  PlaneSource source;
  // Buffer arrival on the host (monotonic clock), for processing_latency_ns.
  std::optional<std::chrono::steady_clock::time_point> arrival;
};

struct PublisherCounters {
  std::uint64_t messages = 0;         // messages handed to ZeroMQ on <serial>/polar
  std::uint64_t preview_messages = 0; // ... on <serial>/preview
  std::uint64_t bytes = 0;            // plane bytes handed to ZeroMQ, all topics
  std::uint64_t publish_errors = 0;   // messages not handed to ZeroMQ (refused, unencodable, too large)
};

class FramePublisher {
public:
  // Validates the config (endpoints, planes, dtype, send_hwm >= 1, preview factor) and the
  // serial (non-empty, no '/'), creates the socket in `context` (which must outlive the
  // publisher) and binds every endpoint. Errors name the key and the value.
  static Result<std::unique_ptr<FramePublisher>> create(zmq::context_t &context, const PublishConfig &config,
                                                        const std::string &serial, PublisherOptions options = {});
  ~FramePublisher();
  FramePublisher(const FramePublisher &) = delete;
  FramePublisher &operator=(const FramePublisher &) = delete;

  // Sends the frame on every stream. An error (nothing sent on that stream, no sequence
  // number used, counted in publish_errors) names the cause. Publisher thread only.
  Status publish(const PublishedFrame &frame);

  // Endpoints as bound: wildcards resolved (tcp://127.0.0.1:* -> tcp://127.0.0.1:40123).
  const std::vector<std::string> &endpoints() const { return endpoints_; }
  // "<serial>/polar", then "<serial>/preview" if enabled.
  const std::vector<std::string> &topics() const { return topics_; }
  // CLOCK_REALTIME ns at creation (FrameHeader.publisher_start_ns).
  std::uint64_t start_ns() const { return start_ns_; }
  // The planes of <serial>/polar, in wire order.
  const std::vector<v1::PlaneKind> &planes() const { return planes_; }
  PlaneDtype dtype() const { return dtype_; }
  PublisherCounters counters() const;
  // Connected subscribers, by key name where known. Any thread.
  std::vector<ConnectedSubscriber> subscribers() const { return tracker_->subscribers(); }
  // Cuts off subscribers whose key is no longer authorised (after a reload); how many. Any thread.
  std::size_t disconnect_unauthorised() { return tracker_->disconnect_unauthorised(); }
  std::uint64_t handshakes_failed() const { return tracker_->handshakes_failed(); }

private:
  struct Stream {
    std::string topic;
    std::vector<v1::PlaneKind> planes;
    int decimation = 1;
    std::uint64_t next_sequence = 1;
  };

  FramePublisher(zmq::context_t &context, PublisherOptions options);
  Status publish_stream(Stream &stream, const PublishedFrame &frame, const PlaneSource &source);
  // Sends one part; false when ZeroMQ refused it.
  bool send_part(zmq::message_t &part, bool more);

  PublisherOptions options_;
  zmq::socket_t socket_;
  std::unique_ptr<SubscriberTracker> tracker_; // after socket_: destroyed before it
  std::vector<std::string> endpoints_;
  std::vector<std::string> topics_;
  std::vector<v1::PlaneKind> planes_;
  PlaneDtype dtype_ = PlaneDtype::F32;
  std::vector<Stream> streams_;
  std::uint64_t start_ns_ = 0;
  // A send that failed after the first part leaves the socket inside a half-sent
  // multipart message, which ZeroMQ cannot abort: the publisher refuses to send from then on.
  bool broken_ = false;

  std::atomic<std::uint64_t> messages_{0};
  std::atomic<std::uint64_t> preview_messages_{0};
  std::atomic<std::uint64_t> bytes_{0};
  std::atomic<std::uint64_t> publish_errors_{0};
};

} // namespace polar::publish
