#pragma once
// The authorised keys of polard: which client CURVE keys may connect, with which role and
// under which name. A file, or a directory of such files (every regular file not starting
// with '.' and not ending with '~', read in name order). One key per line:
//   # role       public key (Z85, 40 characters)            name
//   control      Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID   lab-script
// A line whose first non-blank character is '#' is a comment, and so is the rest of a line
// after its three fields from a '#' on (not inside a field: Z85 keys may hold '#'); blank
// lines are ignored; fields are separated by blanks (spaces, tabs); role is
// subscribe|read|control; name is 1-64 of [A-Za-z0-9._@-], unique; a key at most once.
// Errors are "FILE:LINE: ..." naming what is wrong and what is accepted. A world-writable
// file or directory is refused (anyone could add a key).
//
// AuthorizedKeys is a value: immutable after parsing, safe to read from any thread.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/status.h"

namespace polar::security {

// Each role includes the ones before it: subscribe < read < control.
enum class Role { Subscribe = 1, Read = 2, Control = 3 };
std::string_view role_name(Role role);              // "subscribe", "read", "control"
std::optional<Role> parse_role(std::string_view text); // exactly one of the names above
// Whether `granted` includes `needed`.
inline bool role_includes(Role granted, Role needed) { return static_cast<int>(granted) >= static_cast<int>(needed); }

inline constexpr std::size_t kMaxKeyNameLength = 64;
// 1-64 characters of [A-Za-z0-9._@-].
bool valid_key_name(std::string_view name);

struct AuthorizedKey {
  std::string public_z85;
  Role role = Role::Subscribe;
  std::string name;
  std::string origin; // "FILE:LINE" it came from
};

class AuthorizedKeys {
public:
  AuthorizedKeys() = default;
  // nullptr when the key is not in the table.
  const AuthorizedKey *find(std::string_view public_z85) const;
  const AuthorizedKey *find_by_name(std::string_view name) const;
  // In file order (and, for a directory, file name order).
  const std::vector<AuthorizedKey> &keys() const { return keys_; }
  std::size_t size() const { return keys_.size(); }
  bool empty() const { return keys_.empty(); }

  // Adds a key; refuses a key or a name already present (the message names the earlier
  // origin). Used by the parser; tests may build tables with it.
  Status add(AuthorizedKey key);
  // Adds every key of `other` (the same checks), for the directory form.
  Status merge(const AuthorizedKeys &other);

private:
  std::vector<AuthorizedKey> keys_;
  std::unordered_map<std::string, std::size_t> by_key_;
  std::unordered_map<std::string, std::size_t> by_name_;
};

// Parses the text of one file; `origin` (the file name) starts every error message.
Result<AuthorizedKeys> parse_authorized_keys(const std::string &text, const std::string &origin);
// A file or a directory of files (see above); refuses world-writable files and folders,
// and anything that is neither a regular file nor a directory.
Result<AuthorizedKeys> load_authorized_keys(const std::string &path);

} // namespace polar::security
