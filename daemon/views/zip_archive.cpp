#include "views/zip_archive.h"

#include <archive.h>
#include <archive_entry.h>
#include <ctime>
#include <memory>
#include <set>
#include <string_view>

namespace polar::views {
namespace {

struct ArchiveFree {
  void operator()(archive *a) const { archive_write_free(a); }
};
struct EntryFree {
  void operator()(archive_entry *e) const { archive_entry_free(e); }
};
using ArchivePtr = std::unique_ptr<archive, ArchiveFree>;
using EntryPtr = std::unique_ptr<archive_entry, EntryFree>;

// A plain file name: what unzip puts in the folder and nowhere else (no path, no
// control characters that a terminal or a file manager would interpret).
Status check_name(std::string_view name, const char *what) {
  const std::string shown(name);
  if (name.empty())
    return Status::error(std::string("zip: the ") + what + " name is empty; a plain file name is accepted");
  if (name == "." || name == "..")
    return Status::error(std::string("zip: the ") + what + " name '" + shown + "' is refused; a plain file name is accepted");
  for (unsigned char c : name)
    if (c == '/' || c == '\\' || c < 0x20 || c == 0x7f)
      return Status::error(std::string("zip: the ") + what + " name '" + shown +
                           "' has a '/', '\\' or control character; a plain file name is accepted");
  return {};
}

// libarchive's write callback: everything goes to the caller's vector.
la_ssize_t append(archive *, void *client, const void *buffer, size_t length) {
  auto *out = static_cast<std::vector<std::uint8_t> *>(client);
  const auto *bytes = static_cast<const std::uint8_t *>(buffer);
  out->insert(out->end(), bytes, bytes + length);
  return la_ssize_t(length);
}

Status failed(archive *a, const std::string &doing) {
  const char *why = archive_error_string(a);
  return Status::error("zip: " + doing + ": " + (why ? why : "libarchive error"));
}

} // namespace

Result<std::vector<std::uint8_t>> zip_archive(const EncodedFiles &files, const std::string &folder) {
  if (auto s = check_name(folder, "folder"); !s.ok())
    return s;
  std::set<std::string_view> seen;
  for (const auto &[name, bytes] : files) {
    if (auto s = check_name(name, "file"); !s.ok())
      return s;
    if (!seen.insert(name).second)
      return Status::error("zip: the file name '" + name + "' appears twice; each name is accepted once");
  }

  std::vector<std::uint8_t> out;
  ArchivePtr a(archive_write_new());
  if (!a)
    return Status::error("zip: libarchive could not allocate a writer");
  if (archive_write_set_format_zip(a.get()) != ARCHIVE_OK)
    return failed(a.get(), "zip format");
  if (archive_write_set_options(a.get(), "zip:compression=deflate") != ARCHIVE_OK)
    return failed(a.get(), "deflate");
  // Unblocked: no padding after the central directory (the default 10 KiB blocks would
  // append zeros that some readers take for a broken comment).
  if (archive_write_set_bytes_per_block(a.get(), 0) != ARCHIVE_OK)
    return failed(a.get(), "block size");
  if (archive_write_open2(a.get(), &out, nullptr, append, nullptr, nullptr) != ARCHIVE_OK)
    return failed(a.get(), "open");

  const std::time_t now = std::time(nullptr);
  for (const auto &[name, bytes] : files) {
    EntryPtr e(archive_entry_new());
    if (!e)
      return Status::error("zip: libarchive could not allocate an entry");
    const std::string path = folder + "/" + name;
    archive_entry_set_pathname(e.get(), path.c_str());
    archive_entry_set_filetype(e.get(), AE_IFREG);
    archive_entry_set_perm(e.get(), 0644);
    archive_entry_set_size(e.get(), la_int64_t(bytes.size()));
    archive_entry_set_mtime(e.get(), now, 0);
    if (archive_write_header(a.get(), e.get()) != ARCHIVE_OK)
      return failed(a.get(), "header of " + path);
    if (!bytes.empty() && archive_write_data(a.get(), bytes.data(), bytes.size()) != la_ssize_t(bytes.size()))
      return failed(a.get(), "data of " + path);
  }
  if (archive_write_close(a.get()) != ARCHIVE_OK)
    return failed(a.get(), "close");
  return out;
}

} // namespace polar::views
