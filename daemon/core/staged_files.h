#pragma once
// Output files that appear under their final names only once they were written completely:
// each is written to a temporary name in the same directory (".NAME.XXXXXX.tmp"), every
// write and the close checked and the data flushed to disk, and renamed into place by
// commit(). A run that fails — a full disk, a write error, an error later in the run —
// leaves no file that looks finished: the destructor removes every temporary file that was
// not committed. (A process killed mid-run can leave a ".….tmp" file behind, never a
// truncated NAME.)
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/status.h"

namespace polar {

class StagedFiles {
public:
  explicit StagedFiles(std::string dir) : dir_(std::move(dir)) {}
  ~StagedFiles();
  StagedFiles(const StagedFiles &) = delete;
  StagedFiles &operator=(const StagedFiles &) = delete;

  // Writes `bytes` to a temporary file for DIR/name. The error names the file and the
  // reason (strerror); the temporary file is already removed then.
  Status add(const std::string &name, std::span<const std::uint8_t> bytes);
  // Renames every added file into place, in the order added. On an error the files not
  // yet renamed are removed (the ones already renamed are complete).
  Status commit();

private:
  struct Staged {
    std::string temporary, final_path;
  };
  std::string dir_;
  std::vector<Staged> staged_;
};

// One file written the same way: temporary name, checked writes, rename.
Status write_file_atomically(const std::string &path, std::span<const std::uint8_t> bytes);

} // namespace polar
