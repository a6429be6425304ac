#pragma once
// Waiting for one multipart message in a test, with a timeout instead of a hang.
#include <chrono>
#include <iterator>
#include <optional>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace polar::test {

// Every part of the next message on `socket`, or nullopt if none arrives within `timeout`.
inline std::optional<std::vector<zmq::message_t>> receive(zmq::socket_t &socket, std::chrono::milliseconds timeout) {
  zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, timeout) <= 0)
    return std::nullopt;
  std::vector<zmq::message_t> parts;
  if (!zmq::recv_multipart(socket, std::back_inserter(parts), zmq::recv_flags::dontwait))
    return std::nullopt;
  return parts;
}

} // namespace polar::test
