#include "core/input_file.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace polar {
namespace {

const char *kind_of(mode_t mode) {
  if (S_ISDIR(mode))
    return "a directory";
  if (S_ISFIFO(mode))
    return "a FIFO";
  if (S_ISCHR(mode))
    return "a character device";
  if (S_ISBLK(mode))
    return "a block device";
  if (S_ISSOCK(mode))
    return "a socket";
  return "not a regular file";
}

} // namespace

Result<InputFile> InputFile::open(const std::string &path, const std::string &what) {
  const std::string name = what + " '" + path + "'";
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0)
    return Status::error("cannot open " + name + ": " + std::strerror(errno));
  InputFile file(fd, name);
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    return Status::error("cannot stat " + name + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    return Status::error(name + " is " + kind_of(st.st_mode) + "; accepted: a regular file");
  return file;
}

InputFile::InputFile(InputFile &&other) noexcept : fd_(other.fd_), name_(std::move(other.name_)) { other.fd_ = -1; }

InputFile &InputFile::operator=(InputFile &&other) noexcept {
  if (this != &other) {
    if (fd_ >= 0)
      ::close(fd_);
    fd_ = other.fd_;
    name_ = std::move(other.name_);
    other.fd_ = -1;
  }
  return *this;
}

InputFile::~InputFile() {
  if (fd_ >= 0)
    ::close(fd_);
}

Result<std::vector<std::uint8_t>> InputFile::read_all(std::uint64_t max_bytes) const {
  auto too_large = [&] {
    return Status::error(name_ + " is larger than the limit of " + std::to_string(max_bytes) + " bytes");
  };
  struct stat st {};
  if (::fstat(fd_, &st) == 0 && std::uint64_t(st.st_size) > max_bytes)
    return too_large();
  // Read to the end rather than st_size bytes: the size may change, or be 0 (procfs).
  std::vector<std::uint8_t> bytes;
  std::uint64_t offset = 0;
  std::uint8_t chunk[65536];
  for (;;) {
    const ssize_t n = ::pread(fd_, chunk, sizeof chunk, off_t(offset));
    if (n < 0 && errno == EINTR)
      continue;
    if (n < 0)
      return Status::error("cannot read " + name_ + ": " + std::strerror(errno));
    if (n == 0)
      return bytes;
    offset += std::uint64_t(n);
    if (offset > max_bytes)
      return too_large();
    bytes.insert(bytes.end(), chunk, chunk + n);
  }
}

} // namespace polar
