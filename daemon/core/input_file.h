#pragma once
// A file that comes from outside — a config, a model file, an image: opened without
// blocking, so that a FIFO or a device named as one cannot hang the open; accepted only
// when it is a regular file; read whole with a size cap. Every refusal names the file as
// "<what> '<path>'" and says why (the system's reason, or what the file is instead).
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace polar {

class InputFile {
public:
  // `what` names the kind of file in messages: "config file", "model file", "image".
  static Result<InputFile> open(const std::string &path, const std::string &what);
  InputFile(InputFile &&other) noexcept;
  InputFile &operator=(InputFile &&other) noexcept;
  InputFile(const InputFile &) = delete;
  InputFile &operator=(const InputFile &) = delete;
  ~InputFile();

  int fd() const { return fd_; }
  // "<what> '<path>'", for messages about the file's content.
  const std::string &name() const { return name_; }
  // The whole file, from its start; an error when it holds more than max_bytes.
  Result<std::vector<std::uint8_t>> read_all(std::uint64_t max_bytes) const;

private:
  InputFile(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  int fd_ = -1;
  std::string name_;
};

} // namespace polar
