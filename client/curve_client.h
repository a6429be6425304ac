#pragma once
// The CURVE identity a client socket presents to polard: polard's public key and this
// client's key pair, loaded from the files key_file_choice.h chose. The secret file must
// not be readable by others (security::load_secret_certificate refuses it, naming the
// file, its mode and `chmod 600 FILE`).
#include <optional>
#include <string>
#include <zmq.hpp>

#include "core/status.h"
#include "key_file_choice.h"
#include "security/curve_keys.h"

namespace polarctl {

struct CurveClient {
  std::string server_public_z85;
  polar::security::CurveKeyPair client; // public and secret
  KeyFiles files;                       // where they came from, for messages
};

// Loads both files. An error names the file, where its name came from and what is wrong.
polar::Result<CurveClient> load_curve_client(const KeyFiles &files);

// ZMQ_CURVE_SERVERKEY, ZMQ_CURVE_PUBLICKEY and ZMQ_CURVE_SECRETKEY on `socket`, which must
// not be connected yet. Throws zmq::error_t as cppzmq does (libzmq without CURVE: EINVAL).
void make_curve_client(zmq::socket_t &socket, const CurveClient &curve);

// The first 8 Z85 characters and an ellipsis: enough to tell keys apart in a message.
std::string short_key(const std::string &public_z85);

} // namespace polarctl
