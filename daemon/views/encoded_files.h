#pragma once
// Files built in memory, named, before anything is written: what a snapshot is made of
// (views/snapshot_files.h), staged to a directory by polarctl (core/staged_files.h) or
// zipped by the web view (views/zip_archive.h).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace polar::views {

// (file name, bytes), in the order they were made.
using EncodedFiles = std::vector<std::pair<std::string, std::vector<std::uint8_t>>>;

} // namespace polar::views
