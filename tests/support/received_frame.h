#pragma once
// One message of polard's frame stream in a test: the parts (topic, header, planes) and the
// parsed header; nullopt when the socket's receive timeout passes or the header does not parse.
#include <iterator>
#include <optional>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "polar/v1/frame.pb.h"

namespace polar::test {

struct ReceivedFrame {
  v1::FrameHeader header;
  std::vector<zmq::message_t> parts;
};

inline std::optional<ReceivedFrame> receive_frame(zmq::socket_t &sub) {
  ReceivedFrame r;
  if (!zmq::recv_multipart(sub, std::back_inserter(r.parts)) || r.parts.size() < 2)
    return std::nullopt;
  if (!r.header.ParseFromArray(r.parts[1].data(), int(r.parts[1].size())))
    return std::nullopt;
  return r;
}

} // namespace polar::test
