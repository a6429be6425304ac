#pragma once
// The camera side of the simulated screen's file protocol (scene/lcd_screen_file.h): looks
// at DIR/screen.txt before each frame and, once a new version has gone out in a frame,
// acknowledges it in DIR/shown.txt with that frame's GigE Vision block id.
//
// Which frame carries a new version: the fake camera renders frame k + 1 while it sends
// frame k. When it takes frame k it calls poll(k + 1) (the first index it has not asked the
// renderer for), so a new state applies from frame k + 1 on (LcdScene::show_from), frame k
// and the frames before keep the old one, and every render of a frame shows the state of
// its index. frame_sent(index, id) then writes shown.txt for the first frame sent whose
// index shows the new version: a frame with that id or a later one shows it.
#include <cstdint>
#include <optional>
#include <string>

#include "core/status.h"
#include "scene/lcd_scene.h"

namespace polar::scene {

class LcdScreenLink {
public:
  // `dir` must be a directory (checked by open()).
  static Result<LcdScreenLink> open(LcdScene &scene, const std::string &dir);

  // Reads DIR/screen.txt when its inode, size or modification time changed since the last
  // look. A valid file with a larger version is shown from frame `first_unshown_index` on.
  // Errors (a bad file, an image that cannot be loaded, a version not larger than the last
  // one): "DIR/screen.txt line N (field): ..." or the image's problem, plus which version
  // stays; reported once per file (the next look sees the same file and does nothing).
  // No screen.txt: nothing changes (before the first one the screen is off).
  Status poll(std::uint64_t first_unshown_index);

  // Frame `index` was sent with block id `frame_id`. The first one that shows a version not
  // acknowledged yet writes DIR/shown.txt for it. Errors: shown.txt could not be written.
  Status frame_sent(std::uint64_t index, std::uint64_t frame_id);

  // The last version read from screen.txt (0: none yet) and the last one acknowledged.
  std::uint64_t loaded_version() const { return loaded_version_; }
  std::uint64_t acknowledged_version() const { return acknowledged_version_; }
  const std::string &directory() const { return dir_; }

private:
  LcdScreenLink(LcdScene &scene, std::string dir) : scene_(&scene), dir_(std::move(dir)) {}
  struct FileIdentity {
    std::uint64_t device = 0, inode = 0, size = 0;
    std::int64_t mtime_ns = 0, ctime_ns = 0;
    bool operator==(const FileIdentity &) const = default;
  };
  Status load(std::uint64_t first_unshown_index);

  LcdScene *scene_;
  std::string dir_;
  std::optional<FileIdentity> seen_; // of the screen.txt last read (good or bad)
  std::uint64_t loaded_version_ = 0;
  bool loaded_any_ = false;
  std::uint64_t acknowledged_version_ = 0;
  bool acknowledged_any_ = false;
};

} // namespace polar::scene
