#include "security/curve_keys.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <optional>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include "core/input_file.h"

namespace polar::security {
namespace {

constexpr std::string_view kZ85Alphabet =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
// A certificate is a few hundred bytes; anything much larger is not one.
constexpr std::uint64_t kMaxCertificateBytes = 64 * 1024;

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos)
    return "";
  return std::string(s.substr(b, s.find_last_not_of(" \t\r") - b + 1));
}

std::string octal_mode(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", unsigned(mode & 07777));
  return text;
}

// A value of a zcert line, its quotes ("..." or '...') removed.
std::string unquote(const std::string &value) {
  if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') && value.back() == value.front())
    return value.substr(1, value.size() - 2);
  return value;
}

// The public key of a secret key, from libzmq.
std::optional<std::string> public_of_secret(const std::string &secret_z85) {
  std::array<char, 41> out{};
  if (zmq_curve_public(out.data(), secret_z85.c_str()) != 0)
    return std::nullopt;
  return std::string(out.data(), kZ85KeyLength);
}

Result<std::string> read_certificate(const InputFile &file) {
  auto bytes = file.read_all(kMaxCertificateBytes);
  if (!bytes.ok())
    return bytes.status();
  return std::string(bytes->begin(), bytes->end());
}

std::string timestamp_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &utc);
  return text;
}

// Writes `text` to `path` with exactly `mode`: a temporary file in the same folder, every
// write checked and flushed, then moved into place. Without overwrite, link() puts it in
// place only when `path` does not exist (atomically, no check-then-write race).
Status write_file_with_mode(const std::string &path, const std::string &text, mode_t mode, bool overwrite) {
  const std::string temporary = path + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0)
    return Status::error("cannot create '" + temporary + "': " + std::strerror(errno));
  auto fail = [&](const std::string &what) {
    const int saved = errno;
    ::unlink(temporary.c_str());
    return Status::error(what + " '" + path + "': " + std::strerror(saved));
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR)
      continue;
    if (n < 0) {
      const int saved = errno;
      ::close(fd);
      errno = saved;
      return fail("cannot write");
    }
    done += std::size_t(n);
  }
  // fchmod sets the mode exactly, whatever the umask.
  if (::fchmod(fd, mode) != 0 || ::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    return fail("cannot write");
  }
  if (::close(fd) != 0)
    return fail("cannot write");
  if (overwrite) {
    if (::rename(temporary.c_str(), path.c_str()) != 0)
      return fail("cannot rename into");
    return {};
  }
  if (::link(temporary.c_str(), path.c_str()) != 0) {
    if (errno == EEXIST) {
      ::unlink(temporary.c_str());
      return Status::error("'" + path + "' exists already: refusing to replace a key (overwrite it on purpose, "
                           "e.g. polarctl keygen --force)");
    }
    return fail("cannot create");
  }
  ::unlink(temporary.c_str());
  return {};
}

} // namespace

bool valid_z85_key(std::string_view text) {
  if (text.size() != kZ85KeyLength)
    return false;
  // Each 5 characters are a base-85 number that must fit 32 bits.
  for (std::size_t group = 0; group < text.size(); group += 5) {
    std::uint64_t value = 0;
    for (std::size_t i = group; i < group + 5; ++i) {
      const auto digit = kZ85Alphabet.find(text[i]);
      if (digit == std::string_view::npos)
        return false;
      value = value * 85 + digit;
    }
    if (value > 0xFFFFFFFFu)
      return false;
  }
  std::array<std::uint8_t, 32> bytes{};
  const std::string copy(text);
  return zmq_z85_decode(bytes.data(), copy.c_str()) != nullptr;
}

Result<CurveKeyPair> generate_key_pair() {
  if (!zmq_has("curve"))
    return Status::error("this libzmq was built without CURVE (zmq_has(\"curve\") is false): no keys can be made");
  std::array<char, 41> public_key{}, secret_key{};
  if (zmq_curve_keypair(public_key.data(), secret_key.data()) != 0)
    return Status::error(std::string("zmq_curve_keypair failed: ") + zmq_strerror(zmq_errno()));
  return CurveKeyPair{std::string(public_key.data(), kZ85KeyLength), std::string(secret_key.data(), kZ85KeyLength)};
}

Result<CurveKeyPair> parse_certificate(const std::string &text, const std::string &origin) {
  CurveKeyPair keys;
  std::string section;
  int public_line = 0, secret_line = 0;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    const std::string_view raw(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const std::string where = origin + ":" + std::to_string(line_no) + ": ";
    if (raw.find('\0') != std::string_view::npos)
      return Status::error(where + "a NUL byte; a certificate is text");
    const std::string line = trim(raw);
    if (line.empty() || line.front() == '#')
      continue;
    const bool indented = raw.front() == ' ' || raw.front() == '\t';
    const auto eq = line.find('=');
    if (!indented) {
      if (eq != std::string::npos)
        return Status::error(where + "'" + line + "' is outside a section: expected it indented under 'curve'");
      if (line != "metadata" && line != "curve")
        return Status::error(where + "unknown section '" + line + "': a certificate has 'metadata' and 'curve'");
      section = line;
      continue;
    }
    if (section != "curve")
      continue; // metadata (or lines under it) is not ours to judge
    if (eq == std::string::npos)
      return Status::error(where + "'" + line + "' is not 'NAME = \"VALUE\"'");
    const std::string name = trim(line.substr(0, eq));
    const std::string value = unquote(trim(line.substr(eq + 1)));
    int *seen = name == "public-key" ? &public_line : name == "secret-key" ? &secret_line : nullptr;
    if (!seen)
      return Status::error(where + "unknown key '" + name + "' in 'curve': accepted are public-key and secret-key");
    if (*seen)
      return Status::error(where + name + " again (first at line " + std::to_string(*seen) + "): at most once");
    *seen = line_no;
    if (!valid_z85_key(value))
      return Status::error(where + name + " is not a CURVE key: expected 40 characters of Z85 (got " +
                           std::to_string(value.size()) + " characters" +
                           (value.size() == kZ85KeyLength ? ", not all of the Z85 alphabet" : "") + ")");
    (name == "public-key" ? keys.public_z85 : keys.secret_z85) = value;
  }
  if (keys.public_z85.empty())
    return Status::error(origin + ": no public-key in a 'curve' section: not a ZeroMQ CURVE certificate");
  if (!keys.secret_z85.empty()) {
    const auto derived = public_of_secret(keys.secret_z85);
    if (!derived || *derived != keys.public_z85)
      return Status::error(origin + ": public-key (line " + std::to_string(public_line) +
                           ") is not the public key of secret-key (line " + std::to_string(secret_line) +
                           "): the file was edited or mixes two key pairs");
  }
  return keys;
}

std::string format_certificate(const CurveKeyPair &keys, bool with_secret) {
  std::string text = "#   ****  Generated on " + timestamp_now() + " by polarctl keygen  ****\n";
  if (with_secret) {
    text += "#   ZeroMQ CURVE **Secret** Certificate\n"
            "#   DO NOT PROVIDE THIS FILE TO OTHER USERS nor change its permissions.\n";
  } else {
    text += "#   ZeroMQ CURVE Public Certificate\n"
            "#   Exchange securely, or use a secure mechanism to verify the contents\n"
            "#   of this file after exchange.\n";
  }
  text += "\nmetadata\ncurve\n    public-key = \"" + keys.public_z85 + "\"\n";
  if (with_secret)
    text += "    secret-key = \"" + keys.secret_z85 + "\"\n";
  return text;
}

Result<CurveKeyPair> load_secret_certificate(const std::string &path) {
  auto file = InputFile::open(path, "secret key file");
  if (!file.ok())
    return file.status();
  struct stat st {};
  if (::fstat(file->fd(), &st) != 0)
    return Status::error(file->name() + ": " + std::strerror(errno));
  auto text = read_certificate(*file);
  if (!text.ok())
    return text.status();
  auto keys = parse_certificate(*text, path);
  if (!keys.ok())
    return keys;
  // What the file is first: chmod would not make a public certificate a secret one.
  if (keys->secret_z85.empty())
    return Status::error(path + ": no secret-key: this is a public certificate (.key); the secret one is the "
                                ".key_secret file");
  if (st.st_mode & 007)
    return Status::error(file->name() + " has mode " + octal_mode(st.st_mode) +
                         ": a secret key must not be readable or writable by others (run `chmod 600 " + path + "`)");
  return keys;
}

Result<CurveKeyPair> load_public_certificate(const std::string &path) {
  auto file = InputFile::open(path, "public key file");
  if (!file.ok())
    return file.status();
  auto text = read_certificate(*file);
  if (!text.ok())
    return text.status();
  auto keys = parse_certificate(*text, path);
  if (!keys.ok())
    return keys;
  keys->secret_z85.clear(); // the caller asked for the public key only
  return keys;
}

std::string public_certificate_path(const std::string &secret_path) {
  constexpr std::string_view suffix = "_secret";
  if (secret_path.size() > suffix.size() && secret_path.ends_with(suffix))
    return secret_path.substr(0, secret_path.size() - suffix.size());
  return secret_path;
}

Status write_key_pair(const std::string &prefix, const CurveKeyPair &keys, bool overwrite) {
  if (!valid_z85_key(keys.public_z85) || !valid_z85_key(keys.secret_z85))
    return Status::error("write_key_pair: the key pair for '" + prefix + "' is not two Z85 CURVE keys");
  const std::string public_path = prefix + ".key", secret_path = prefix + ".key_secret";
  if (!overwrite)
    for (const auto &path : {public_path, secret_path}) {
      struct stat st {};
      if (::lstat(path.c_str(), &st) == 0)
        return Status::error("'" + path + "' exists already: refusing to replace a key (overwrite it on purpose, "
                             "e.g. polarctl keygen --force)");
    }
  // The secret first: a half-written pair is then a secret without its public file, which
  // the next try reports as existing rather than a public key nobody holds the secret of.
  if (auto s = write_file_with_mode(secret_path, format_certificate(keys, true), 0600, overwrite); !s.ok())
    return s;
  return write_file_with_mode(public_path, format_certificate(keys, false), 0644, overwrite);
}

} // namespace polar::security
