#pragma once
// A zip archive in memory (libarchive): the web view's snapshot download.
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"
#include "views/encoded_files.h"

namespace polar::views {

// Every file under `folder`/ (a plain name, no '/'), deflated, with the current time as
// its modification time. Names must be plain file names (no '/', not "." or ".."), each once.
Result<std::vector<std::uint8_t>> zip_archive(const EncodedFiles &files, const std::string &folder);

} // namespace polar::views
