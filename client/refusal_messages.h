#pragma once
// What polarctl says when polard refuses it — a handshake its socket monitor saw fail, or
// a request answered PERMISSION_DENIED — so that the user knows which key or option to
// change instead of waiting for a timeout (README, "Remote access"). Also used, word for
// word, by client/python/polar_subscriber.py.
#include <string>

#include "curve_client.h"
#include "handshake_monitor.h"

namespace polarctl {

// `curve`: the identity the socket presented, nullptr for the NULL mechanism.
std::string handshake_refusal_message(const std::string &endpoint, const HandshakeFailure &failure,
                                      const CurveClient *curve);

// A PERMISSION_DENIED reply: polard's message names the role needed and the key's role.
std::string permission_denied_message(const std::string &endpoint, const std::string &polard_message);

} // namespace polarctl
