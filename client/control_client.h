#pragma once
// One request/reply exchange with polard's control socket (proto/README.md §4): a DEALER
// sends [empty][Request] and receives [empty][Reply][plane]...; a daemon that is not
// running or does not answer in time is a clear error, never a hang.
#include <chrono>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "polar/v1/control.pb.h"

namespace polarctl {

struct ControlReply {
  polar::v1::Reply reply;
  std::vector<zmq::message_t> planes; // parts after the Reply (snapshots)
};

polar::Result<ControlReply> exchange(const std::string &endpoint, const polar::v1::Request &request,
                                     std::chrono::milliseconds timeout);

// The endpoint from --endpoint, or from the [control] endpoint of --serial's config file
// (--config-dir, default /etc/polard). The error says which flag is missing or wrong.
polar::Result<std::string> resolve_endpoint(const std::string &endpoint, const std::string &serial,
                                            const std::string &config_dir);

} // namespace polarctl
