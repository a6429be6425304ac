#include "frame_subscriber.h"

#include <cerrno>
#include <zmq_addon.hpp>

#include "handshake_probe.h"
#include "refusal_messages.h"

namespace polarctl {

std::size_t dtype_size(polar::v1::PlaneDtype dtype) {
  switch (dtype) {
  case polar::v1::PLANE_DTYPE_F32: return 4;
  case polar::v1::PLANE_DTYPE_U16: return 2;
  case polar::v1::PLANE_DTYPE_U8: return 1;
  default: return 0;
  }
}

FrameSubscriber::FrameSubscriber(const std::string &endpoint, const std::string &topic)
    : endpoint_(endpoint), topic_(topic), socket_(context_, zmq::socket_type::sub) {}

polar::Result<std::unique_ptr<FrameSubscriber>> FrameSubscriber::open(const std::string &endpoint,
                                                                      const std::string &topic, int receive_hwm,
                                                                      const CurveClient *curve) {
  try {
    std::unique_ptr<FrameSubscriber> s(new FrameSubscriber(endpoint, topic));
    s->socket_.set(zmq::sockopt::linger, 0);
    s->socket_.set(zmq::sockopt::rcvhwm, receive_hwm);
    s->socket_.set(zmq::sockopt::subscribe, topic);
    if (curve) {
      s->curve_ = *curve;
      make_curve_client(s->socket_, *curve);
    }
    auto monitor = HandshakeMonitor::attach(s->context_, s->socket_); // before connect: sees the first handshake
    if (!monitor.ok())
      return monitor.status();
    s->monitor_ = std::move(*monitor);
    s->socket_.connect(endpoint);
    return s;
  } catch (const zmq::error_t &e) {
    return polar::Status::error("publish endpoint '" + endpoint + "': " + e.what());
  }
}

polar::Result<PublishedFrame> FrameSubscriber::next(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0)
      break;
    std::vector<zmq::message_t> parts;
    try {
      zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}, {monitor_->events().handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 2, left);
      if (items[1].revents & ZMQ_POLLIN)
        if (auto failure = monitor_->take_failure())
          if (auto settled = settle_failure(*failure, endpoint_, zmq::socket_type::sub, curve_.has_value()))
            return polar::Status::error(handshake_refusal_message(endpoint_, *settled, curve_ ? &*curve_ : nullptr));
      if (!(items[0].revents & ZMQ_POLLIN) ||
          !zmq::recv_multipart(socket_, std::back_inserter(parts), zmq::recv_flags::dontwait))
        continue;
    } catch (const zmq::error_t &e) {
      if (e.num() == EINTR)
        return polar::Status::error("interrupted");
      return polar::Status::error("receiving from " + endpoint_ + ": " + e.what());
    }
    // Byte-prefix subscription: "S/polar" also matches "S/polar2"; keep the exact topic.
    if (parts.empty() || parts[0].to_string_view() != topic_)
      continue;
    PublishedFrame frame;
    if (parts.size() < 2 || !frame.header.ParseFromArray(parts[1].data(), int(parts[1].size())))
      return polar::Status::error("malformed message on " + topic_ + ": no valid FrameHeader part");
    if (std::size_t(frame.header.planes_size()) != parts.size() - 2)
      return polar::Status::error("malformed message on " + topic_ + ": header describes " +
                                  std::to_string(frame.header.planes_size()) + " planes but " +
                                  std::to_string(parts.size() - 2) + " plane parts arrived");
    for (int i = 0; i < frame.header.planes_size(); ++i) {
      const auto &d = frame.header.planes(i);
      const std::size_t expected = std::size_t(d.width()) * d.height() * dtype_size(d.dtype());
      if (dtype_size(d.dtype()) != 0 && parts[std::size_t(2 + i)].size() != expected)
        return polar::Status::error("malformed message on " + topic_ + ": plane " + std::to_string(i) + " has " +
                                    std::to_string(parts[std::size_t(2 + i)].size()) + " bytes, its descriptor says " +
                                    std::to_string(expected));
    }
    for (std::size_t i = 2; i < parts.size(); ++i)
      frame.planes.push_back(std::move(parts[i]));
    return frame;
  }
  return polar::Status::error("no frame on " + topic_ + " from " + endpoint_ + " within " +
                              std::to_string(timeout.count()) + " ms");
}

} // namespace polarctl
