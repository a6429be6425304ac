#pragma once
// The shared memory that carries frames from the camera worker to polard: a memfd of
// `slots` fixed-size slots. The worker creates it (FrameRingWriter), sizes it, seals it
// against shrinking and growing (a parent reading a mapping of a file that shrank would
// die of SIGBUS) and passes the fd; polard maps it read-only (FrameRingReader) only after
// checking the seals and the size, and copies a slot out before using any byte.
#include <cstddef>
#include <cstdint>
#include <span>

#include "camera/worker_channel.h"
#include "core/status.h"

namespace polar::camera {

// The worker's side: writable mapping of a new sealed memfd.
class FrameRingWriter {
public:
  static Result<FrameRingWriter> create(std::uint32_t slots, std::uint64_t slot_bytes);
  FrameRingWriter(FrameRingWriter &&o) noexcept;
  FrameRingWriter &operator=(FrameRingWriter &&o) noexcept;
  ~FrameRingWriter();

  int fd() const { return fd_.get(); }
  std::uint32_t slots() const { return slots_; }
  std::uint64_t slot_bytes() const { return slot_bytes_; }
  std::span<std::uint8_t> slot(std::uint32_t i) { return {base_ + i * slot_bytes_, slot_bytes_}; }

private:
  FrameRingWriter() = default;
  UniqueFd fd_;
  std::uint8_t *base_ = nullptr;
  std::uint32_t slots_ = 0;
  std::uint64_t slot_bytes_ = 0;
};

// polard's side: a read-only mapping of a ring the worker passed.
class FrameRingReader {
public:
  // Refused: not a memfd sealed against shrinking (F_SEAL_SHRINK), smaller than
  // slots * slot_bytes, or the mapping failed.
  static Result<FrameRingReader> map(UniqueFd fd, std::uint32_t slots, std::uint64_t slot_bytes);
  FrameRingReader(FrameRingReader &&o) noexcept;
  FrameRingReader &operator=(FrameRingReader &&o) noexcept;
  ~FrameRingReader();

  // Bytes [0, bytes) of slot i; the caller has checked i < slots and bytes <= slot_bytes.
  std::span<const std::uint8_t> slot(std::uint32_t i, std::uint64_t bytes) const {
    return {base_ + i * slot_bytes_, bytes};
  }

private:
  FrameRingReader() = default;
  const std::uint8_t *base_ = nullptr;
  std::size_t length_ = 0;
  std::uint64_t slot_bytes_ = 0;
};

} // namespace polar::camera
