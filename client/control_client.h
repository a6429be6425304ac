#pragma once
// One request/reply exchange with polard's control socket (proto/README.md §4): a DEALER
// sends [empty][Request] and receives [empty][Reply][plane]...; a daemon that is not
// running, does not answer in time, or refuses the handshake (CURVE: the key, the
// mechanism; seen by a socket monitor, refusal_messages.h) is a clear error, never a hang.
#include <chrono>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "curve_client.h"
#include "polar/v1/control.pb.h"

namespace polarctl {

struct ControlReply {
  polar::v1::Reply reply;
  std::vector<zmq::message_t> planes; // parts after the Reply (snapshots)
};

// `curve`: the CURVE identity to present; nullptr for the NULL mechanism.
polar::Result<ControlReply> exchange(const std::string &endpoint, const polar::v1::Request &request,
                                     std::chrono::milliseconds timeout, const CurveClient *curve = nullptr);

// The daemon a --endpoint or --serial names.
struct DaemonAddress {
  std::string control_endpoint;
  std::string config_path;       // --serial's config file ("" for --endpoint)
  std::string server_secret_key; // its [security] server_secret_key ("" if none)
};

// From --endpoint, or from the [control] endpoint of --serial's config file (--config-dir,
// default /etc/polard). The error says which flag is missing or wrong.
polar::Result<DaemonAddress> resolve_daemon(const std::string &endpoint, const std::string &serial,
                                            const std::string &config_dir);

} // namespace polarctl
