#include "control_client.h"

#include <zmq_addon.hpp>

#include "config/daemon_config.h"
#include "endpoint_probe.h"
#include "handshake_monitor.h"
#include "handshake_probe.h"
#include "refusal_messages.h"

namespace polarctl {

polar::Result<ControlReply> exchange(const std::string &endpoint, const polar::v1::Request &request,
                                     std::chrono::milliseconds timeout, const CurveClient *curve) {
  try {
    zmq::context_t context(1);
    zmq::socket_t socket(context, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::sndtimeo, int(timeout.count()));
    if (curve)
      make_curve_client(socket, *curve);
    auto monitor = HandshakeMonitor::attach(context, socket); // before connect: sees the first handshake
    if (!monitor.ok())
      return monitor.status();
    socket.connect(endpoint);
    std::string bytes;
    request.SerializeToString(&bytes);
    std::array<zmq::const_buffer, 2> parts = {zmq::buffer(std::string_view()), zmq::buffer(bytes)};
    if (!zmq::send_multipart(socket, parts))
      return polar::Status::error("could not send to " + endpoint);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::vector<zmq::message_t> reply;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0)
        return polar::Status::error(no_answer_message(endpoint, long(timeout.count())));
      zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0},
                                 {(*monitor)->events().handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 2, left);
      if (items[1].revents & ZMQ_POLLIN)
        if (auto failure = (*monitor)->take_failure())
          if (auto settled = settle_failure(*failure, endpoint, zmq::socket_type::dealer, curve != nullptr))
            return polar::Status::error(handshake_refusal_message(endpoint, *settled, curve));

      if ((items[0].revents & ZMQ_POLLIN) &&
          zmq::recv_multipart(socket, std::back_inserter(reply), zmq::recv_flags::dontwait))
        break;
    }
    if (reply.size() < 2 || reply[0].size() != 0)
      return polar::Status::error("malformed reply from " + endpoint);
    ControlReply out;
    if (!out.reply.ParseFromArray(reply[1].data(), int(reply[1].size())))
      return polar::Status::error("reply from " + endpoint + " is not a polar.v1.Reply");
    for (std::size_t i = 2; i < reply.size(); ++i)
      out.planes.push_back(std::move(reply[i]));
    return out;
  } catch (const zmq::error_t &e) {
    return polar::Status::error("control endpoint '" + endpoint + "': " + e.what());
  }
}

polar::Result<DaemonAddress> resolve_daemon(const std::string &endpoint, const std::string &serial,
                                            const std::string &config_dir) {
  if (!endpoint.empty() && !serial.empty())
    return polar::Status::error("give either --endpoint or --serial, not both");
  if (!endpoint.empty())
    return DaemonAddress{endpoint, {}, {}};
  if (serial.empty())
    return polar::Status::error("say which daemon: --endpoint tcp://HOST:PORT or --serial SERIAL");
  auto path = polar::config_path_for_serial(serial, config_dir);
  if (!path.ok())
    return path.status();
  auto config = polar::load_daemon_config(*path);
  if (!config.ok())
    return polar::Status::error("--serial " + serial + ": " + config.message());
  if (config->control.endpoint.find('*') != std::string::npos)
    return polar::Status::error(*path + ": [control] endpoint '" + config->control.endpoint +
                                "' is a wildcard; use --endpoint with the port polard logged");
  return DaemonAddress{config->control.endpoint, *path, config->security.server_secret_key};
}

} // namespace polarctl
