#include "camera/frame_ring.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>
#include <utility>

namespace polar::camera {
namespace {

std::string os_error(const char *what) { return std::string(what) + ": " + std::strerror(errno); }

} // namespace

Result<FrameRingWriter> FrameRingWriter::create(std::uint32_t slots, std::uint64_t slot_bytes) {
  FrameRingWriter w;
  w.fd_ = UniqueFd(::memfd_create("polar-frame-ring", MFD_CLOEXEC | MFD_ALLOW_SEALING));
  if (!w.fd_)
    return Status::error("camera worker: " + os_error("memfd_create"));
  const std::uint64_t length = std::uint64_t(slots) * slot_bytes;
  if (::ftruncate(w.fd_.get(), off_t(length)) != 0)
    return Status::error("camera worker: " + os_error("ftruncate of the frame ring"));
  if (::fcntl(w.fd_.get(), F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL) != 0)
    return Status::error("camera worker: " + os_error("sealing the frame ring"));
  void *p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, w.fd_.get(), 0);
  if (p == MAP_FAILED)
    return Status::error("camera worker: " + os_error("mmap of the frame ring"));
  w.base_ = static_cast<std::uint8_t *>(p);
  w.slots_ = slots;
  w.slot_bytes_ = slot_bytes;
  return w;
}

FrameRingWriter::FrameRingWriter(FrameRingWriter &&o) noexcept
    : fd_(std::move(o.fd_)), base_(std::exchange(o.base_, nullptr)), slots_(o.slots_), slot_bytes_(o.slot_bytes_) {}

FrameRingWriter &FrameRingWriter::operator=(FrameRingWriter &&o) noexcept {
  if (this != &o) {
    this->~FrameRingWriter();
    new (this) FrameRingWriter(std::move(o));
  }
  return *this;
}

FrameRingWriter::~FrameRingWriter() {
  if (base_)
    ::munmap(base_, std::size_t(slots_) * slot_bytes_);
}

Result<FrameRingReader> FrameRingReader::map(UniqueFd fd, std::uint32_t slots, std::uint64_t slot_bytes) {
  const int seals = ::fcntl(fd.get(), F_GET_SEALS);
  if (seals < 0)
    return Status::error("camera worker frame ring refused: not a sealable memfd (" + os_error("F_GET_SEALS") + ")");
  if (!(seals & F_SEAL_SHRINK) || !(seals & F_SEAL_SEAL))
    return Status::error("camera worker frame ring refused: not sealed against shrinking (seals " +
                         std::to_string(seals) + ")");
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0)
    return Status::error("camera worker frame ring refused: " + os_error("fstat"));
  const std::uint64_t length = std::uint64_t(slots) * slot_bytes;
  if (!S_ISREG(st.st_mode) || std::uint64_t(st.st_size) < length)
    return Status::error("camera worker frame ring refused: " + std::to_string(st.st_size) + " bytes, less than " +
                         std::to_string(slots) + " slots of " + std::to_string(slot_bytes));
  void *p = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, fd.get(), 0);
  if (p == MAP_FAILED)
    return Status::error("camera worker frame ring refused: " + os_error("mmap"));
  FrameRingReader r;
  r.base_ = static_cast<const std::uint8_t *>(p);
  r.length_ = length;
  r.slot_bytes_ = slot_bytes;
  return r; // the mapping keeps the memory; the fd closes here
}

FrameRingReader::FrameRingReader(FrameRingReader &&o) noexcept
    : base_(std::exchange(o.base_, nullptr)), length_(o.length_), slot_bytes_(o.slot_bytes_) {}

FrameRingReader &FrameRingReader::operator=(FrameRingReader &&o) noexcept {
  if (this != &o) {
    this->~FrameRingReader();
    new (this) FrameRingReader(std::move(o));
  }
  return *this;
}

FrameRingReader::~FrameRingReader() {
  if (base_)
    ::munmap(const_cast<std::uint8_t *>(base_), length_);
}

} // namespace polar::camera
