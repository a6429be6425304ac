#include "security/authorized_keys.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sys/stat.h>

#include "core/input_file.h"
#include "security/curve_keys.h"

namespace polar::security {
namespace {

// An authorised-keys file holds a line per key; a megabyte is thousands of keys.
constexpr std::uint64_t kMaxFileBytes = 1 << 20;

constexpr const char *kLineFormat =
    "expected 'ROLE KEY NAME': ROLE subscribe, read or control; KEY a client's public key (40 characters of "
    "Z85, as in its .key file); NAME 1-64 of A-Z a-z 0-9 . _ @ -";

std::vector<std::string_view> blank_separated(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t pos = 0;
  while (true) {
    pos = line.find_first_not_of(" \t", pos);
    if (pos == std::string_view::npos)
      break;
    const std::size_t end = std::min(line.find_first_of(" \t", pos), line.size());
    fields.push_back(line.substr(pos, end - pos));
    pos = end;
  }
  return fields;
}

// A field quoted for a message, cut short: a pasted secret or a binary line stays short.
std::string quoted(std::string_view field) {
  constexpr std::size_t kShown = 48;
  std::string out = "'" + std::string(field.substr(0, kShown));
  return out + (field.size() > kShown ? "...'" : "'");
}

std::string octal_mode(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", unsigned(mode & 07777));
  return text;
}

Status refuse_world_writable(const std::string &what, const std::string &path, const struct stat &st) {
  if (!(st.st_mode & S_IWOTH))
    return {};
  return Status::error(what + " '" + path + "' is writable by everyone (mode " + octal_mode(st.st_mode) +
                       "): anyone could add a key; run `chmod o-w " + path + "`");
}

Result<AuthorizedKeys> load_file(const std::string &path) {
  auto file = InputFile::open(path, "authorised keys file");
  if (!file.ok())
    return file.status();
  struct stat st {};
  if (::fstat(file->fd(), &st) != 0)
    return Status::error(file->name() + ": " + std::strerror(errno));
  if (auto s = refuse_world_writable("authorised keys file", path, st); !s.ok())
    return s;
  auto bytes = file->read_all(kMaxFileBytes);
  if (!bytes.ok())
    return bytes.status();
  return parse_authorized_keys(std::string(bytes->begin(), bytes->end()), path);
}

// Files an editor or a package manager leaves beside the real ones are not keys.
bool is_key_file_name(const std::string &name) {
  return !name.empty() && name.front() != '.' && name.back() != '~';
}

} // namespace

std::string_view role_name(Role role) {
  switch (role) {
  case Role::Subscribe:
    return "subscribe";
  case Role::Read:
    return "read";
  case Role::Control:
    return "control";
  }
  return "unknown";
}

std::optional<Role> parse_role(std::string_view text) {
  for (Role role : {Role::Subscribe, Role::Read, Role::Control})
    if (text == role_name(role))
      return role;
  return std::nullopt;
}

bool valid_key_name(std::string_view name) {
  return !name.empty() && name.size() <= kMaxKeyNameLength && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
           c == '@' || c == '-';
  });
}

const AuthorizedKey *AuthorizedKeys::find(std::string_view public_z85) const {
  const auto it = by_key_.find(std::string(public_z85));
  return it == by_key_.end() ? nullptr : &keys_[it->second];
}

const AuthorizedKey *AuthorizedKeys::find_by_name(std::string_view name) const {
  const auto it = by_name_.find(std::string(name));
  return it == by_name_.end() ? nullptr : &keys_[it->second];
}

Status AuthorizedKeys::add(AuthorizedKey key) {
  if (const AuthorizedKey *earlier = find(key.public_z85))
    return Status::error(key.origin + ": key " + key.public_z85 + " is already authorised at " + earlier->origin +
                         " (as '" + earlier->name + "'): each key at most once, with one role");
  if (const AuthorizedKey *earlier = find_by_name(key.name))
    return Status::error(key.origin + ": name '" + key.name + "' is already used at " + earlier->origin +
                         ": each name at most once (it names the key in logs and status)");
  by_key_.emplace(key.public_z85, keys_.size());
  by_name_.emplace(key.name, keys_.size());
  keys_.push_back(std::move(key));
  return {};
}

Status AuthorizedKeys::merge(const AuthorizedKeys &other) {
  for (const auto &key : other.keys())
    if (auto s = add(key); !s.ok())
      return s;
  return {};
}

Result<AuthorizedKeys> parse_authorized_keys(const std::string &text, const std::string &origin) {
  AuthorizedKeys table;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    std::string_view line(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const std::string where = origin + ":" + std::to_string(line_no);
    if (!line.empty() && line.back() == '\r')
      line.remove_suffix(1);
    if (line.find('\0') != std::string_view::npos)
      return Status::error(where + ": a NUL byte; an authorised keys file is text");
    const auto fields = blank_separated(line);
    if (fields.empty() || fields.front().front() == '#')
      continue;
    if (fields.size() < 3)
      return Status::error(where + ": " + std::to_string(fields.size()) + " field" + (fields.size() == 1 ? "" : "s") +
                           ", " + kLineFormat);
    if (fields.size() > 3 && fields[3].front() != '#')
      return Status::error(where + ": " + quoted(fields[3]) +
                           " after the name: a line is 'ROLE KEY NAME', a name has no blanks, a comment starts "
                           "with '#'");
    const auto role = parse_role(fields[0]);
    if (!role)
      return Status::error(where + ": role " + quoted(fields[0]) + " is not one of subscribe, read, control");
    if (!valid_z85_key(fields[1]))
      return Status::error(where + ": key " + quoted(fields[1]) + " is not a CURVE public key: expected 40 " +
                           "characters of Z85 (got " + std::to_string(fields[1].size()) +
                           "), the public-key of the client's .key file");
    if (!valid_key_name(fields[2]))
      return Status::error(where + ": name " + quoted(fields[2]) + " is not 1-" + std::to_string(kMaxKeyNameLength) +
                           " of A-Z a-z 0-9 . _ @ -");
    if (auto s = table.add({std::string(fields[1]), *role, std::string(fields[2]), where}); !s.ok())
      return s;
  }
  return table;
}

Result<AuthorizedKeys> load_authorized_keys(const std::string &path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return Status::error("authorised keys '" + path + "': " + std::strerror(errno));
  if (!S_ISDIR(st.st_mode))
    return load_file(path); // InputFile refuses what is not a regular file
  if (auto s = refuse_world_writable("authorised keys directory", path, st); !s.ok())
    return s;
  std::vector<std::string> names;
  std::error_code error;
  for (std::filesystem::directory_iterator it(path, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    std::error_code type_error;
    if (is_key_file_name(name) && it->is_regular_file(type_error))
      names.push_back(name);
  }
  if (error)
    return Status::error("authorised keys directory '" + path + "': " + error.message());
  std::sort(names.begin(), names.end());
  AuthorizedKeys table;
  for (const auto &name : names) {
    auto part = load_file((std::filesystem::path(path) / name).string());
    if (!part.ok())
      return part.status();
    if (auto s = table.merge(*part); !s.ok())
      return s;
  }
  return table;
}

} // namespace polar::security
