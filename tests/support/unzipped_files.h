#pragma once
// A zip's entries read back by libarchive, for tests of what polard zips (views/zip_archive.h,
// the web view's /snapshot.zip). Test targets that include this link LibArchive.
#include <archive.h>
#include <archive_entry.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "views/encoded_files.h"

namespace polar::test {

// (path, bytes) of every entry, in order; every entry must be a regular file read to its end.
inline views::EncodedFiles unzipped_files(const std::vector<std::uint8_t> &zip) {
  struct ReadFree {
    void operator()(archive *a) const { archive_read_free(a); }
  };
  std::unique_ptr<archive, ReadFree> a(archive_read_new());
  archive_read_support_format_zip(a.get());
  EXPECT_EQ(archive_read_open_memory(a.get(), zip.data(), zip.size()), ARCHIVE_OK) << archive_error_string(a.get());
  views::EncodedFiles out;
  archive_entry *e = nullptr;
  while (archive_read_next_header(a.get(), &e) == ARCHIVE_OK) {
    std::vector<std::uint8_t> bytes;
    std::uint8_t buffer[8192];
    la_ssize_t n;
    while ((n = archive_read_data(a.get(), buffer, sizeof buffer)) > 0)
      bytes.insert(bytes.end(), buffer, buffer + n);
    EXPECT_EQ(n, 0) << archive_error_string(a.get());
    EXPECT_EQ(archive_entry_filetype(e), AE_IFREG);
    out.emplace_back(archive_entry_pathname(e), std::move(bytes));
  }
  return out;
}

} // namespace polar::test
