#include "security/security_files.h"

namespace polar::security {

Result<std::optional<LoadedSecurity>> load_security(const SecurityConfig &config) {
  if (!config.curve())
    return std::optional<LoadedSecurity>();
  if (config.authorized_keys.empty()) // parse_daemon_config refuses this; a hand-made config may not
    return Status::error("[security] server_secret_key is set without authorized_keys: set both or neither");
  auto server = load_secret_certificate(config.server_secret_key);
  if (!server.ok())
    return Status::error("[security] server_secret_key: " + server.message());
  auto keys = load_authorized_keys(config.authorized_keys);
  if (!keys.ok())
    return Status::error("[security] authorized_keys: " + keys.message());
  return std::optional<LoadedSecurity>(LoadedSecurity{std::move(server).value(), std::move(keys).value()});
}

} // namespace polar::security
