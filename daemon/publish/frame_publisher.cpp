#include "publish/frame_publisher.h"

#include <algorithm>
#include <utility>

#include "core/clock.h"

namespace polar::publish {
namespace {

zmq::message_t copy_message(const std::string &bytes) { return zmq::message_t(bytes.data(), bytes.size()); }

} // namespace

FramePublisher::FramePublisher(zmq::context_t &context, PublisherOptions options)
    : options_(std::move(options)), socket_(context, zmq::socket_type::pub), start_ns_(realtime_ns()) {
  options_.security.reset(); // create() uses it; no copy of the secret key stays here
}

FramePublisher::~FramePublisher() = default;

Result<std::unique_ptr<FramePublisher>> FramePublisher::create(zmq::context_t &context, const PublishConfig &config,
                                                               const std::string &serial, PublisherOptions options) {
  if (serial.empty())
    return Status::error("camera serial is empty; the topic prefix needs the camera's DeviceSerialNumber");
  if (serial.find('/') != std::string::npos)
    return Status::error("camera serial '" + serial + "' contains '/', which separates topic prefix and stream");
  if (config.endpoints.empty())
    return Status::error("[publish] endpoint: no endpoint configured; accepted: one or more ZeroMQ endpoints, "
                         "e.g. tcp://127.0.0.1:5555");
  if (config.planes.empty())
    return Status::error("[publish] planes: empty; accepted: a comma-separated subset of intensity, aolp, dolp, "
                         "s1, s2, raw");
  if (config.send_hwm < 1)
    return Status::error("[publish] send_hwm=" + std::to_string(config.send_hwm) + " is not accepted; accepted: >= 1");
  if (config.preview_downscale != 0 && !valid_preview_factor(config.preview_downscale))
    return Status::error("[publish] preview_downscale=" + std::to_string(config.preview_downscale) +
                         " is not accepted; accepted: 0 (off), 2, 4, 8");
  if (options.max_message_bytes == 0)
    return Status::error("publisher max_message_bytes must be positive");

  std::vector<v1::PlaneKind> planes;
  for (const auto &name : config.planes) {
    auto kind = plane_kind_from_name(name);
    if (!kind)
      return Status::error("[publish] planes: " + kind.message());
    if (std::find(planes.begin(), planes.end(), *kind) != planes.end())
      return Status::error("[publish] planes: '" + name + "' listed twice; each plane at most once");
    planes.push_back(*kind);
  }

  std::unique_ptr<FramePublisher> pub(new FramePublisher(context, options));
  pub->planes_ = planes;
  pub->dtype_ = config.dtype;
  try {
    // Queued frames are worthless at shutdown: never let closing the socket wait for them.
    pub->socket_.set(zmq::sockopt::linger, 0);
    // Set before binding: the HWM applies to the pipes of connections made afterwards.
    pub->socket_.set(zmq::sockopt::sndhwm, config.send_hwm);
  } catch (const zmq::error_t &e) {
    return Status::error(std::string("cannot configure the PUB socket: ") + e.what());
  }
  security::ZapAuthenticator *authenticator = nullptr;
  if (options.security) {
    authenticator = options.security->authenticator;
    if (!authenticator)
      return Status::error("publisher: CURVE needs the ZAP authenticator, which is not running");
    // Before the bind: a connection accepted earlier would use the NULL mechanism.
    if (auto curve = security::make_curve_server(pub->socket_, options.security->server, security::kPublishZapDomain);
        !curve.ok())
      return Status::error("publisher: " + curve.message());
  }
  // Before the bind too, so that no connection goes unseen.
  auto tracker = SubscriberTracker::start(context, pub->socket_, authenticator);
  if (!tracker.ok())
    return tracker.status();
  pub->tracker_ = std::move(*tracker);
  for (const auto &endpoint : config.endpoints) {
    try {
      pub->socket_.bind(endpoint);
      pub->endpoints_.push_back(pub->socket_.get(zmq::sockopt::last_endpoint));
    } catch (const zmq::error_t &e) {
      return Status::error("[publish] endpoint=" + endpoint + ": cannot bind: " + e.what() +
                           "; accepted: a ZeroMQ endpoint such as tcp://127.0.0.1:5555 or tcp://127.0.0.1:*");
    }
  }

  pub->streams_.push_back(Stream{serial + "/polar", planes, 1});
  if (config.preview_downscale != 0) {
    Stream preview{serial + "/preview", {}, config.preview_downscale};
    for (auto kind : planes) // the box filter makes neither the mosaic nor the confidence planes
      if (kind != v1::PLANE_KIND_RAW && kind != v1::PLANE_KIND_VALIDITY && kind != v1::PLANE_KIND_AOLP_SIGMA)
        preview.planes.push_back(kind);
    if (!preview.planes.empty())
      pub->streams_.push_back(std::move(preview));
  }
  for (const auto &s : pub->streams_)
    pub->topics_.push_back(s.topic);
  return pub;
}

PublisherCounters FramePublisher::counters() const {
  PublisherCounters c;
  c.messages = messages_.load(std::memory_order_relaxed);
  c.preview_messages = preview_messages_.load(std::memory_order_relaxed);
  c.bytes = bytes_.load(std::memory_order_relaxed);
  c.publish_errors = publish_errors_.load(std::memory_order_relaxed);
  return c;
}

Status FramePublisher::publish(const PublishedFrame &frame) {
  Status first_error;
  for (Stream &stream : streams_) {
    Status s;
    if (stream.decimation == 1) {
      s = publish_stream(stream, frame, frame.source);
    } else if (!frame.source.planes) {
      s = Status::error("stream " + stream.topic + ": the frame has no demosaiced planes to preview");
    } else {
      auto small = downscale_planes(*frame.source.planes, stream.decimation);
      if (small) {
        PlaneSource preview;
        preview.planes = std::make_shared<const PolarPlanes>(std::move(small).value());
        preview.pixel_bits = frame.source.pixel_bits;
        s = publish_stream(stream, frame, preview);
      } else {
        s = Status::error("stream " + stream.topic + ": " + small.message());
      }
    }
    if (!s.ok()) {
      publish_errors_.fetch_add(1, std::memory_order_relaxed);
      if (first_error.ok())
        first_error = s;
    }
  }
  return first_error;
}

Status FramePublisher::publish_stream(Stream &stream, const PublishedFrame &frame, const PlaneSource &source) {
  if (broken_)
    return Status::error("stream " + stream.topic + ": the socket failed in the middle of a message; not sending");

  std::vector<EncodedPlane> planes;
  planes.reserve(stream.planes.size());
  std::size_t total = 0;
  for (auto kind : stream.planes) {
    auto plane = encode_plane(source, kind, dtype_);
    if (!plane)
      return Status::error("stream " + stream.topic + ": " + plane.message());
    total += plane->bytes;
    planes.push_back(std::move(plane).value());
  }
  if (total > options_.max_message_bytes)
    return Status::error("stream " + stream.topic + ": message of " + std::to_string(total) +
                         " plane bytes exceeds the limit of " + std::to_string(options_.max_message_bytes));

  v1::FrameHeader header = frame.header;
  header.set_camera_serial(stream.topic.substr(0, stream.topic.find('/')));
  header.set_sequence(stream.next_sequence);
  header.set_publisher_start_ns(start_ns_);
  header.set_decimation(std::uint32_t(stream.decimation));
  // One more than the errors counted so far would be a guess; report what is known now.
  header.mutable_drops()->set_publish_errors(publish_errors_.load(std::memory_order_relaxed));
  header.clear_planes();
  for (const auto &p : planes)
    *header.add_planes() = p.descriptor;
  if (frame.arrival) {
    const auto latency = std::chrono::steady_clock::now() - *frame.arrival;
    header.set_processing_latency_ns(std::uint64_t(
        std::max<std::int64_t>(0, std::chrono::duration_cast<std::chrono::nanoseconds>(latency).count())));
  }
  std::string header_bytes;
  if (!header.SerializeToString(&header_bytes))
    return Status::error("stream " + stream.topic + ": cannot serialise the FrameHeader");

  zmq::message_t topic_part = copy_message(stream.topic);
  if (!send_part(topic_part, true))
    return Status::error("stream " + stream.topic + ": ZeroMQ refused the message (" + zmq_strerror(zmq_errno()) + ")");
  // From here on the message is ZeroMQ's: PUB accepts the remaining parts of a message
  // whose first part it accepted, and a failure cannot be rolled back.
  zmq::message_t header_part = copy_message(header_bytes);
  bool ok = send_part(header_part, true);
  for (std::size_t i = 0; ok && i < planes.size(); ++i) {
    zmq::message_t part = zero_copy_message(planes[i]);
    ok = send_part(part, i + 1 < planes.size());
  }
  if (!ok) {
    broken_ = true;
    return Status::error("stream " + stream.topic + ": ZeroMQ failed in the middle of a message (" +
                         zmq_strerror(zmq_errno()) + ")");
  }
  ++stream.next_sequence;
  (stream.decimation == 1 ? messages_ : preview_messages_).fetch_add(1, std::memory_order_relaxed);
  bytes_.fetch_add(total, std::memory_order_relaxed);
  return Status();
}

bool FramePublisher::send_part(zmq::message_t &part, bool more) {
  const auto flags = more ? (zmq::send_flags::sndmore | zmq::send_flags::dontwait) : zmq::send_flags::dontwait;
  try {
    return socket_.send(part, flags).has_value();
  } catch (const zmq::error_t &) {
    return false;
  }
}

} // namespace polar::publish
