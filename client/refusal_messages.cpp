#include "refusal_messages.h"

#include <cstdio>

namespace polarctl {

std::string handshake_refusal_message(const std::string &endpoint, const HandshakeFailure &failure,
                                      const CurveClient *curve) {
  const std::string at = "polard at " + endpoint;
  switch (failure.kind) {
  case HandshakeFailure::Kind::Auth:
    if (!curve)
      return at + " refused the handshake (ZAP status " + std::to_string(failure.value) + ")";
    if (failure.value == 400)
      return at + " did not accept this key (public key " + short_key(curve->client.public_z85) + " of " +
             curve->files.client_key + " is not among its authorised keys): its administrator adds the line " +
             "printed by `polarctl keygen` to polard's [security] authorized_keys and reloads polard " +
             "(README, 'Remote access')";
    return at + " could not check this key (ZAP status " + std::to_string(failure.value) +
           ", see polard's log); try again";
  case HandshakeFailure::Kind::MechanismMismatch:
    if (!curve)
      return at + " requires a CURVE key: pass --server-key and --client-key (README, 'Remote access')";
    return at + " does not use CURVE: leave out --server-key (given by " + curve->files.server_key_from + ")";
  case HandshakeFailure::Kind::NoDetail:
    if (curve)
      return at + " broke off the CURVE handshake: the server key " + curve->files.server_key + " (from " +
             curve->files.server_key_from +
             ") is probably not this polard's public key (the .key file next to its [security] server_secret_key)";
    return at + " broke off the handshake (error " + std::to_string(failure.value) + ")";
  case HandshakeFailure::Kind::Protocol: break;
  }
  char code[16];
  std::snprintf(code, sizeof code, "0x%08x", unsigned(failure.value));
  return at + " refused the handshake (ZeroMQ protocol error " + code + "): is this polard's endpoint?";
}

std::string permission_denied_message(const std::string &endpoint, const std::string &polard_message) {
  return "polard at " + endpoint + " did not accept this key (" + polard_message + ")";
}

} // namespace polarctl
