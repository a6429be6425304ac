#pragma once
// CURVE key pairs (libzmq's CurveZMQ) and their files in CZMQ's "zcert" format, which
// pyzmq's zmq.auth.load_certificate also reads:
//   NAME.key         the public key, mode 0644
//   NAME.key_secret  the public and the secret key, mode 0600 (never readable by others)
// Keys are written as Z85 text (40 characters for 32 bytes). Every function is a pure
// function of its arguments (and the files it names): safe from any thread.
#include <string>
#include <string_view>

#include "core/status.h"

namespace polar::security {

inline constexpr std::size_t kZ85KeyLength = 40; // Z85 of a 32-byte CURVE key

struct CurveKeyPair {
  std::string public_z85;
  std::string secret_z85; // empty: public key only
};

// 40 characters of the Z85 alphabet that decode to 32 bytes.
bool valid_z85_key(std::string_view text);
// A fresh pair from libzmq (zmq_curve_keypair); fails where libzmq was built without CURVE.
Result<CurveKeyPair> generate_key_pair();
// Parses zcert text: a "curve" section with public-key (required) and secret-key
// (optional) in double or single quotes; a "metadata" section is accepted and ignored;
// '#' comments and blank lines are ignored. `origin` names the text in error messages.
// When both keys are given, the public key must be the one of the secret key.
Result<CurveKeyPair> parse_certificate(const std::string &text, const std::string &origin);
// zcert text: the public certificate, or the secret one (with_secret, needs secret_z85).
std::string format_certificate(const CurveKeyPair &keys, bool with_secret);
// A .key_secret file: it must hold a secret key and must not be readable or writable by
// others (mode & 007 == 0; the message names the file, its mode and `chmod 600 FILE`).
Result<CurveKeyPair> load_secret_certificate(const std::string &path);
// A .key (or a .key_secret: then only its public key is kept, secret_z85 stays empty).
Result<CurveKeyPair> load_public_certificate(const std::string &path);
// "/etc/polard/keys/server.key_secret" -> "/etc/polard/keys/server.key"; a path that does
// not end in "_secret" is returned unchanged.
std::string public_certificate_path(const std::string &secret_path);
// Writes PREFIX.key (0644) and PREFIX.key_secret (0600), each atomically (a temporary
// file in the same folder, then rename). Existing files are refused unless overwrite.
Status write_key_pair(const std::string &prefix, const CurveKeyPair &keys, bool overwrite);

} // namespace polar::security
