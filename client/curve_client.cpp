#include "curve_client.h"

namespace polarctl {

polar::Result<CurveClient> load_curve_client(const KeyFiles &files) {
  auto server = polar::security::load_public_certificate(files.server_key);
  if (!server.ok())
    return polar::Status::error("server key (" + files.server_key_from + "): " + server.message());
  auto client = polar::security::load_secret_certificate(files.client_key);
  if (!client.ok())
    return polar::Status::error("client key (" + files.client_key_from + "): " + client.message());
  if (client->public_z85 == server->public_z85)
    return polar::Status::error("client key " + files.client_key + " has the same public key as the server key " +
                                files.server_key + ": the server key is polard's .key (next to its [security] "
                                "server_secret_key), the client key one of your own (polarctl keygen)");
  return CurveClient{server->public_z85, std::move(*client), files};
}

void make_curve_client(zmq::socket_t &socket, const CurveClient &curve) {
  socket.set(zmq::sockopt::curve_serverkey, curve.server_public_z85);
  socket.set(zmq::sockopt::curve_publickey, curve.client.public_z85);
  socket.set(zmq::sockopt::curve_secretkey, curve.client.secret_z85);
}

std::string short_key(const std::string &public_z85) { return public_z85.substr(0, 8) + "\u2026"; }

} // namespace polarctl
