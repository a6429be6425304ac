#include "core/staged_files.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <filesystem>
#include <unistd.h>

namespace polar {
namespace {

std::string errno_text(int e) { return std::strerror(e); }

} // namespace

StagedFiles::~StagedFiles() {
  for (const auto &s : staged_)
    ::unlink(s.temporary.c_str());
}

Status StagedFiles::add(const std::string &name, std::span<const std::uint8_t> bytes) {
  const std::string final_path = dir_ + "/" + name;
  std::string pattern = dir_ + "/." + name + ".XXXXXX.tmp";
  const int fd = ::mkostemps(pattern.data(), 4, O_CLOEXEC);
  if (fd < 0)
    return Status::error("could not write '" + final_path + "': cannot create a temporary file in '" + dir_ +
                         "': " + errno_text(errno));
  auto failed = [&](const char *what) {
    const int e = errno;
    ::close(fd);
    ::unlink(pattern.c_str());
    return Status::error("could not write '" + final_path + "': " + what + errno_text(e));
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0) {
      if (n == 0)
        errno = ENOSPC;
      return failed("");
    }
    done += std::size_t(n);
  }
  // Data on disk before the name appears (delayed allocation can fail only now on some
  // file systems); mode 0644 less the umask, as a plain create would give.
  if (::fsync(fd) != 0)
    return failed("flushing to disk: ");
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(pattern.c_str());
    return Status::error("could not write '" + final_path + "': " + errno_text(e));
  }
  staged_.push_back({pattern, final_path});
  return {};
}

Status StagedFiles::commit() {
  while (!staged_.empty()) {
    const Staged s = staged_.front();
    if (::rename(s.temporary.c_str(), s.final_path.c_str()) != 0)
      return Status::error("could not move '" + s.temporary + "' into place as '" + s.final_path +
                           "': " + errno_text(errno));
    staged_.erase(staged_.begin());
  }
  return {};
}

Status write_file_atomically(const std::string &path, std::span<const std::uint8_t> bytes) {
  const std::filesystem::path p(path);
  StagedFiles files(p.has_parent_path() ? p.parent_path().string() : ".");
  if (auto s = files.add(p.filename().string(), bytes); !s)
    return s;
  return files.commit();
}

} // namespace polar
