#include "daemon_target.h"

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "control_client.h"
#include "key_file_choice.h"
#include "refusal_messages.h"

namespace polarctl {

void add_target_options(OptionParser &p) {
  p.add_value("endpoint", "URL", "control endpoint of polard, e.g. tcp://127.0.0.1:5556");
  p.add_value("serial", "S", "camera serial: the endpoint is read from DIR/S.conf");
  p.add_value("config-dir", "DIR", "directory of polard's config files", "/etc/polard");
  p.add_value("timeout", "MS", "how long to wait for each answer of polard", "5000");
  p.add_value("server-key", "FILE", "polard's public CURVE key (.key); --serial: the one beside server_secret_key");
  p.add_value("client-key", "FILE",
              "your secret key (.key_secret); else $POLARCTL_CLIENT_KEY, ~/.config/polarctl/client.key_secret");
}

namespace {

// The target at `endpoint` or `serial` (one of them empty), its key files chosen and loaded.
std::optional<DaemonTarget> target_of(const OptionParser &p, long timeout_ms, const std::string &endpoint,
                                      const std::string &serial) {
  auto daemon = resolve_daemon(endpoint, serial, p.value("config-dir").value_or("/etc/polard"));
  if (!daemon.ok()) {
    p.usage_error(daemon.message());
    return std::nullopt;
  }
  KeyFileInputs inputs;
  inputs.server_key_option = p.value("server-key").value_or("");
  inputs.client_key_option = p.value("client-key").value_or("");
  inputs.config_server_secret_key = daemon->server_secret_key;
  inputs.config_path = daemon->config_path;
  if (const char *env = std::getenv("POLARCTL_CLIENT_KEY"))
    inputs.client_key_env = env;
  inputs.home_default = default_client_key_path();
  std::error_code ec;
  inputs.home_default_exists = !inputs.home_default.empty() && std::filesystem::exists(inputs.home_default, ec);
  for (const std::string name : {"server-key", "client-key"})
    if (p.has(name) && p.value(name)->empty()) {
      p.usage_error("--" + name + " needs a FILE, not an empty value");
      return std::nullopt;
    }
  auto files = choose_key_files(inputs);
  if (!files.ok()) {
    p.usage_error(files.message());
    return std::nullopt;
  }
  DaemonTarget target{daemon->control_endpoint, std::chrono::milliseconds(timeout_ms), std::nullopt, serial};
  if (*files) {
    auto curve = load_curve_client(**files);
    if (!curve.ok()) {
      p.usage_error(curve.message());
      return std::nullopt;
    }
    target.curve = std::move(*curve);
  }
  return target;
}

std::optional<long> timeout_of(const OptionParser &p) {
  std::string error;
  const auto ms = p.integer("timeout", 1, 600000, error);
  if (!error.empty()) {
    p.usage_error(error);
    return std::nullopt;
  }
  return ms.value_or(5000);
}

} // namespace

std::optional<DaemonTarget> parse_target(const OptionParser &p) {
  const auto ms = timeout_of(p);
  if (!ms)
    return std::nullopt;
  return target_of(p, *ms, p.value("endpoint").value_or(""), p.value("serial").value_or(""));
}

std::optional<std::vector<DaemonTarget>> parse_targets(const OptionParser &p) {
  const auto ms = timeout_of(p);
  if (!ms)
    return std::nullopt;
  std::vector<DaemonTarget> targets;
  for (const auto &endpoint : p.values("endpoint")) {
    if (endpoint.empty()) {
      p.usage_error("--endpoint needs a URL, not an empty value");
      return std::nullopt;
    }
    auto target = target_of(p, *ms, endpoint, "");
    if (!target)
      return std::nullopt;
    targets.push_back(std::move(*target));
  }
  for (const auto &serial : p.values("serial")) {
    auto target = target_of(p, *ms, "", serial);
    if (!target)
      return std::nullopt;
    targets.push_back(std::move(*target));
  }
  if (targets.empty()) {
    p.usage_error("say which daemons: --endpoint tcp://HOST:PORT or --serial SERIAL, once for each");
    return std::nullopt;
  }
  return targets;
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

std::string refusal_text(const polar::v1::Reply &reply, std::string_view command, const std::string &endpoint) {
  const std::string prefix = "polarctl " + std::string(command) + ": ";
  if (reply.error().code() == polar::v1::ERROR_CODE_PERMISSION_DENIED)
    return prefix + permission_denied_message(endpoint, reply.error().message());
  return prefix + "polard refused: " +
         polar::v1::ErrorCode_Name(reply.error().code()).substr(sizeof("ERROR_CODE_") - 1) + ": " +
         reply.error().message();
}

int report_refusal(const polar::v1::Reply &reply, std::string_view command, const std::string &endpoint) {
  std::cerr << refusal_text(reply, command, endpoint) << "\n";
  return 1;
}

std::optional<ControlReply> ask_daemon(const DaemonTarget &target, const polar::v1::Request &request,
                                       std::string_view command, std::optional<std::chrono::milliseconds> timeout) {
  auto reply = exchange(target.control_endpoint, request, timeout.value_or(target.timeout), target.curve_client());
  if (!reply.ok()) {
    std::cerr << "polarctl " << command << ": " << reply.message() << "\n";
    return std::nullopt;
  }
  if (reply->reply.has_error()) {
    report_refusal(reply->reply, command, target.control_endpoint);
    return std::nullopt;
  }
  return std::move(*reply);
}

} // namespace polarctl
