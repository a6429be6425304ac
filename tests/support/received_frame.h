#pragma once
// One message of polard's frame stream in a test: the parts (topic, header, planes) and the
// parsed header; nullopt when the socket's receive timeout passes or the header does not parse.
#include <cmath>
#include <cstdint>
#include <cstring>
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

// The sensor codes of the frame's raw plane (f32, value = code / (2^bits - 1)): exact after
// rounding. nullopt when the frame has no f32 raw plane or its part has the wrong size.
inline std::optional<std::vector<std::uint16_t>> raw_plane_codes(const ReceivedFrame &r) {
  for (int i = 0; i < r.header.planes_size(); ++i) {
    const auto &d = r.header.planes(i);
    if (d.kind() != v1::PLANE_KIND_RAW || d.dtype() != v1::PLANE_DTYPE_F32)
      continue;
    const auto &part = r.parts[std::size_t(2 + i)];
    const std::size_t n = std::size_t(d.width()) * d.height();
    if (part.size() != n * sizeof(float))
      return std::nullopt;
    const double full = double((1u << r.header.pixel_bits()) - 1u);
    std::vector<std::uint16_t> codes(n);
    for (std::size_t k = 0; k < n; ++k) {
      float v;
      std::memcpy(&v, static_cast<const char *>(part.data()) + k * sizeof v, sizeof v);
      codes[k] = std::uint16_t(std::lround(double(v) * d.scale() * full + d.offset() * full));
    }
    return codes;
  }
  return std::nullopt;
}

} // namespace polar::test
