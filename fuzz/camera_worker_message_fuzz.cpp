// The frame hand-over from the camera worker (docs/camera-worker.md): arbitrary bytes as a
// sequence of worker datagrams through decode_worker_message() and FrameAcceptor, exactly
// what polard runs on each datagram its worker sends (camera/worker_messages.h).
// Input: chunks of [2-byte little-endian length][datagram]; a chunk longer than what is
// left takes the rest. Each input starts a fresh acceptor (as a new worker does) with no
// ring; a decoded Ring message becomes the current ring, as in WorkerHost.
// Invariants checked (abort = a finding): a decoded frame's geometry is sane and its byte
// count is image_bytes() of it; an accepted frame fits its ring's slot and its id is
// ahead of the session's previous accepted id (never the same id twice in a session).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <span>
#include <variant>

#include "camera/worker_messages.h"
#include "core/pixel_format.h"

namespace {

using namespace polar::camera;

void require(bool condition) {
  if (!condition)
    std::abort();
}

void check_geometry(const polar::camera::FrameGeometry &g) {
  require(g.format != nullptr);
  require(g.width >= 2 && g.width <= kMaxWorkerFrameSide && g.width % 2 == 0);
  require(g.height >= 2 && g.height <= kMaxWorkerFrameSide && g.height % 2 == 0);
  require(g.offset_x >= 0 && g.offset_y >= 0);
  require(g.phase ==
          polar::MosaicPhase::for_region(g.offset_x, g.offset_y, g.width, g.height, g.reverse_x, g.reverse_y));
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  std::span<const std::uint8_t> input(data, size);
  FrameAcceptor acceptor;
  std::optional<std::uint64_t> last_session, last_id;
  while (!input.empty()) {
    std::size_t length = input.size();
    if (input.size() >= 2) {
      length = std::size_t(input[0]) | std::size_t(input[1]) << 8;
      input = input.subspan(2);
      length = std::min(length, input.size());
    }
    const std::span<const std::uint8_t> datagram = input.first(length);
    input = input.subspan(length);

    polar::Result<WorkerMessage> m = decode_worker_message(datagram);
    if (!m) {
      require(!m.message().empty());
      continue;
    }
    if (const auto *ring = std::get_if<WorkerRing>(&*m)) {
      require(ring->slots >= 1 && ring->slots <= kMaxWorkerRingSlots);
      require(ring->slot_bytes >= 1 && ring->slot_bytes <= kMaxWorkerSlotBytes);
      acceptor.set_ring(*ring);
    } else if (const auto *frame = std::get_if<WorkerFrame>(&*m)) {
      check_geometry(frame->geometry);
      require(frame->frame_id != 0);
      require(frame->bytes == polar::image_bytes(*frame->geometry.format, frame->geometry.width, frame->geometry.height));
      const FrameVerdict verdict = acceptor.accept(*frame);
      if (verdict.kind != FrameVerdict::Accepted) {
        require(!verdict.message.empty());
        continue;
      }
      require(acceptor.ring().has_value());
      require(frame->ring == acceptor.ring()->ring);
      require(frame->slot < acceptor.ring()->slots);
      require(frame->bytes <= acceptor.ring()->slot_bytes);
      if (last_session && *last_session == frame->session) {
        require(frame->frame_id != *last_id);
        require(frame_id_ahead(*last_id, frame->frame_id));
      } else if (last_session) {
        require(frame->session > *last_session);
      }
      last_session = frame->session;
      last_id = frame->frame_id;
    } else if (const auto *status = std::get_if<WorkerStatus>(&*m)) {
      if (status->status.geometry)
        check_geometry(*status->status.geometry);
      require(status->status.last_error.size() <= kMaxWorkerTextBytes);
    } else if (const auto *log = std::get_if<WorkerLog>(&*m)) {
      require(log->text.size() <= kMaxWorkerTextBytes);
    }
  }
  return 0;
}
