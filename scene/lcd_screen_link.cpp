#include "scene/lcd_screen_link.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sys/stat.h>

#include "core/input_file.h"

namespace polar::scene {
namespace {
std::int64_t nanoseconds(const timespec &t) { return std::int64_t(t.tv_sec) * 1'000'000'000 + t.tv_nsec; }
} // namespace

Result<LcdScreenLink> LcdScreenLink::open(LcdScene &scene, const std::string &dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    return Status::error("screen directory '" + dir + "' is not a directory" +
                         (ec ? " (" + ec.message() + ")" : std::string()));
  return LcdScreenLink(scene, dir);
}

Status LcdScreenLink::poll(std::uint64_t first_unshown_index) {
  const std::string path = (std::filesystem::path(dir_) / kScreenFileName).string();
  struct stat st{};
  if (::stat(path.c_str(), &st) != 0) {
    seen_.reset(); // gone (or not there yet): a file that appears again is read again
    return {};
  }
  const FileIdentity now{std::uint64_t(st.st_dev), std::uint64_t(st.st_ino), std::uint64_t(st.st_size),
                         nanoseconds(st.st_mtim), nanoseconds(st.st_ctim)};
  if (seen_ && *seen_ == now)
    return {};
  seen_ = now; // also when it cannot be read: reported once, not every frame
  return load(first_unshown_index);
}

Status LcdScreenLink::load(std::uint64_t first_unshown_index) {
  const std::string path = (std::filesystem::path(dir_) / kScreenFileName).string();
  const std::string keeps = loaded_any_ ? "; the screen keeps showing version " + std::to_string(loaded_version_)
                                        : "; the screen stays off";
  auto input = InputFile::open(path, "screen file");
  if (!input)
    return Status::error(input.message() + keeps);
  // The identity of the file actually read (it may have been replaced since the stat).
  struct stat st{};
  if (::fstat(input->fd(), &st) == 0)
    seen_ = FileIdentity{std::uint64_t(st.st_dev), std::uint64_t(st.st_ino), std::uint64_t(st.st_size),
                         nanoseconds(st.st_mtim), nanoseconds(st.st_ctim)};
  auto bytes = input->read_all(kMaxScreenFileBytes);
  if (!bytes)
    return Status::error(bytes.message() + keeps);
  const std::string text(bytes->begin(), bytes->end());
  auto file = parse_screen_file(text);
  if (!file)
    return Status::error(path + " " + file.message() + keeps);
  if (loaded_any_ && file->version <= loaded_version_)
    return Status::error(path + " line 2 (version): " + std::to_string(file->version) +
                         " is not larger than the last version read, " + std::to_string(loaded_version_) + keeps);
  auto state = load_screen_state(dir_, *file);
  if (!state)
    return Status::error(path + " (version " + std::to_string(file->version) + "): " + state.message() + keeps);
  scene_->show_from(first_unshown_index, *state);
  loaded_version_ = file->version;
  loaded_any_ = true;
  return {};
}

Status LcdScreenLink::frame_sent(std::uint64_t index, std::uint64_t frame_id) {
  const auto state = scene_->state_at(index);
  if (!state || (acknowledged_any_ && state->version <= acknowledged_version_))
    return {};
  if (Status st = write_shown_file(dir_, state->version, frame_id); !st)
    return st; // tried again with the next frame
  acknowledged_version_ = state->version;
  acknowledged_any_ = true;
  return {};
}

} // namespace polar::scene
