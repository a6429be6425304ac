#include "daemon_target.h"

#include <iostream>

#include "control_client.h"

namespace polarctl {

void add_target_options(OptionParser &p) {
  p.add_value("endpoint", "URL", "control endpoint of polard, e.g. tcp://127.0.0.1:5556");
  p.add_value("serial", "S", "camera serial: the endpoint is read from DIR/S.conf");
  p.add_value("config-dir", "DIR", "directory of polard's config files", "/etc/polard");
  p.add_value("timeout", "MS", "how long to wait for each answer of polard", "5000");
}

std::optional<DaemonTarget> parse_target(const OptionParser &p) {
  std::string error;
  const auto ms = p.integer("timeout", 1, 600000, error);
  if (!error.empty()) {
    p.usage_error(error);
    return std::nullopt;
  }
  auto endpoint = resolve_endpoint(p.value("endpoint").value_or(""), p.value("serial").value_or(""),
                                   p.value("config-dir").value_or("/etc/polard"));
  if (!endpoint.ok()) {
    p.usage_error(endpoint.message());
    return std::nullopt;
  }
  return DaemonTarget{*endpoint, std::chrono::milliseconds(ms.value_or(5000))};
}

polar::v1::Request new_request(std::string_view command) {
  static std::uint64_t next_id = 1;
  polar::v1::Request request;
  request.set_request_id(next_id++);
  request.set_client("polarctl " + std::string(command));
  return request;
}

polar::v1::Request status_request(std::string_view command) {
  polar::v1::Request request = new_request(command);
  request.mutable_status();
  return request;
}

int report_refusal(const polar::v1::Reply &reply, std::string_view command) {
  std::cerr << "polarctl " << command << ": polard refused: "
            << polar::v1::ErrorCode_Name(reply.error().code()).substr(sizeof("ERROR_CODE_") - 1) << ": "
            << reply.error().message() << "\n";
  return 1;
}

std::optional<ControlReply> ask_daemon(const DaemonTarget &target, const polar::v1::Request &request,
                                       std::string_view command, std::optional<std::chrono::milliseconds> timeout) {
  auto reply = exchange(target.control_endpoint, request, timeout.value_or(target.timeout));
  if (!reply.ok()) {
    std::cerr << "polarctl " << command << ": " << reply.message() << "\n";
    return std::nullopt;
  }
  if (reply->reply.has_error()) {
    report_refusal(reply->reply, command);
    return std::nullopt;
  }
  return std::move(*reply);
}

} // namespace polarctl
