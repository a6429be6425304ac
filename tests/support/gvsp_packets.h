#pragma once
// GigE Vision stream (GVSP) packets as an attacker on the network would send them: the
// hostile-input tests spray these at polard's stream socket. Layouts (GigE Vision 2.0,
// §25 "GVSP"): standard header = status(2) block_id(2) format(1) packet_id(3); with the
// extended-ID flag (0x80 in the format byte) = status(2) flags(2) format(1) reserved(3)
// block_id(8) packet_id(4). Formats: 1 leader, 2 trailer, 3 payload. Big-endian.
#include <cstdint>
#include <vector>

namespace polar::test::gvsp {

inline constexpr std::uint8_t kLeader = 1, kTrailer = 2, kPayload = 3, kExtendedId = 0x80;

inline void put_be(std::vector<std::uint8_t> &out, std::uint64_t value, int bytes) {
  for (int i = bytes - 1; i >= 0; --i)
    out.push_back(std::uint8_t(value >> (8 * i)));
}

// The 20-byte datagram that made Aravis 0.8.26 g_malloc ~57 GB and abort the process:
// an extended-ID trailer for block 5 whose packet id is 0xd5033c2a.
inline std::vector<std::uint8_t> crafted_trailer() {
  std::vector<std::uint8_t> p;
  put_be(p, 0, 2);          // status
  put_be(p, 0, 2);          // flags
  p.push_back(kExtendedId | kTrailer);
  put_be(p, 0, 3);          // reserved
  put_be(p, 5, 8);          // block id
  put_be(p, 0xd5033c2a, 4); // packet id
  return p;
}

inline std::vector<std::uint8_t> header(std::uint16_t block_id, std::uint8_t format, std::uint32_t packet_id) {
  std::vector<std::uint8_t> p;
  put_be(p, 0, 2); // status: success
  put_be(p, block_id, 2);
  p.push_back(format);
  put_be(p, packet_id, 3);
  return p;
}

// An image leader (packet 0) announcing `width` x `height` of `pixel_format` (PFNC).
inline std::vector<std::uint8_t> image_leader(std::uint16_t block_id, std::uint32_t pixel_format, std::uint32_t width,
                                              std::uint32_t height, std::uint64_t timestamp) {
  auto p = header(block_id, kLeader, 0);
  put_be(p, 0, 2);      // reserved
  put_be(p, 0x0001, 2); // payload type: image
  put_be(p, timestamp, 8);
  put_be(p, pixel_format, 4);
  put_be(p, width, 4);
  put_be(p, height, 4);
  put_be(p, 0, 4); // offset x
  put_be(p, 0, 4); // offset y
  put_be(p, 0, 2); // padding x
  put_be(p, 0, 2); // padding y
  return p;
}

inline std::vector<std::uint8_t> payload(std::uint16_t block_id, std::uint32_t packet_id,
                                         const std::vector<std::uint8_t> &data) {
  auto p = header(block_id, kPayload, packet_id);
  p.insert(p.end(), data.begin(), data.end());
  return p;
}

inline std::vector<std::uint8_t> image_trailer(std::uint16_t block_id, std::uint32_t packet_id, std::uint32_t height) {
  auto p = header(block_id, kTrailer, packet_id);
  put_be(p, 0, 2);      // reserved
  put_be(p, 0x0001, 2); // payload type: image
  put_be(p, height, 4);
  return p;
}

} // namespace polar::test::gvsp
