#include "publish_endpoint.h"

namespace polarctl {

std::string tcp_host(const std::string &endpoint) {
  if (!endpoint.starts_with("tcp://"))
    return {};
  const std::string rest = endpoint.substr(6);
  const auto colon = rest.rfind(':');
  return colon == std::string::npos ? std::string() : rest.substr(0, colon);
}

std::string reachable_publish_endpoint(const std::string &publish, const std::string &control) {
  const std::string host = tcp_host(publish);
  if (host != "0.0.0.0" && host != "*" && host != "[::]" && host != "::")
    return publish;
  const std::string control_host = tcp_host(control);
  if (control_host.empty())
    return publish;
  return "tcp://" + control_host + publish.substr(6 + host.size());
}

} // namespace polarctl
