// The security layer's parsers of outside text (security/authorized_keys.h, curve_keys.h):
// byte 0 picks one, the rest is the text.
//  - even: an authorised keys file through parse_authorized_keys(). An accepted table has
//    only valid keys, names and roles, each key and name once, each found by find() and
//    find_by_name(); written back as "ROLE KEY NAME" lines it parses to the same table.
//  - odd: a key file through parse_certificate(). An accepted certificate has a valid
//    public key and, with a secret key, the public key of that secret (libzmq's
//    zmq_curve_public); format_certificate() of it parses back to the same keys.
// The file checks around them (modes, directories) are the caller's, not the input's.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <zmq.h>

#include "security/authorized_keys.h"
#include "security/curve_keys.h"

namespace {

using namespace polar::security;

void require(bool condition) {
  if (!condition)
    std::abort();
}

void check_authorized_keys(const std::string &text) {
  auto table = parse_authorized_keys(text, "fuzz");
  if (!table.ok()) {
    require(table.message().rfind("fuzz:", 0) == 0); // every error names FILE:LINE
    return;
  }
  std::set<std::string> keys, names;
  std::string again;
  for (const auto &key : table->keys()) {
    require(valid_z85_key(key.public_z85));
    require(valid_key_name(key.name));
    require(parse_role(role_name(key.role)) == key.role);
    require(keys.insert(key.public_z85).second && names.insert(key.name).second);
    require(table->find(key.public_z85) == &key && table->find_by_name(key.name) == &key);
    require(key.origin.rfind("fuzz:", 0) == 0);
    again += std::string(role_name(key.role)) + " " + key.public_z85 + " " + key.name + "\n";
  }
  auto reread = parse_authorized_keys(again, "again");
  require(reread.ok() && reread->size() == table->size());
  for (std::size_t i = 0; i < table->size(); ++i) {
    const auto &a = table->keys()[i], &b = reread->keys()[i];
    require(a.public_z85 == b.public_z85 && a.role == b.role && a.name == b.name);
  }
}

void check_certificate(const std::string &text) {
  auto keys = parse_certificate(text, "fuzz.key");
  if (!keys.ok()) {
    require(keys.message().rfind("fuzz.key", 0) == 0);
    return;
  }
  require(valid_z85_key(keys->public_z85));
  if (!keys->secret_z85.empty()) {
    require(valid_z85_key(keys->secret_z85));
    std::array<char, 41> derived{};
    require(zmq_curve_public(derived.data(), keys->secret_z85.c_str()) == 0);
    require(keys->public_z85 == derived.data());
  }
  const bool with_secret = !keys->secret_z85.empty();
  auto again = parse_certificate(format_certificate(*keys, with_secret), "again");
  require(again.ok() && again->public_z85 == keys->public_z85 && again->secret_z85 == keys->secret_z85);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  if (size == 0)
    return 0;
  const std::string text(reinterpret_cast<const char *>(data) + 1, size - 1);
  if (data[0] % 2 == 0)
    check_authorized_keys(text);
  else
    check_certificate(text);
  return 0;
}
