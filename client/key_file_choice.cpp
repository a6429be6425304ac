#include "key_file_choice.h"

#include <cstdlib>

#include "security/curve_keys.h"

namespace polarctl {

polar::Result<std::optional<KeyFiles>> choose_key_files(const KeyFileInputs &in) {
  KeyFiles files;
  if (!in.server_key_option.empty()) {
    files.server_key = in.server_key_option;
    files.server_key_from = "--server-key";
  } else if (!in.config_server_secret_key.empty()) {
    files.server_key = polar::security::public_certificate_path(in.config_server_secret_key);
    files.server_key_from = in.config_path + " [security] server_secret_key";
  }
  if (files.server_key.empty()) {
    if (!in.client_key_option.empty())
      return polar::Status::error("--client-key needs --server-key FILE (polard's public .key; with --serial it is "
                                  "read from the config's [security] server_secret_key)");
    return std::optional<KeyFiles>();
  }
  if (!in.client_key_option.empty()) {
    files.client_key = in.client_key_option;
    files.client_key_from = "--client-key";
  } else if (!in.client_key_env.empty()) {
    files.client_key = in.client_key_env;
    files.client_key_from = "$POLARCTL_CLIENT_KEY";
  } else if (in.home_default_exists && !in.home_default.empty()) {
    files.client_key = in.home_default;
    files.client_key_from = in.home_default;
  } else {
    return polar::Status::error(
        "polard uses CURVE (server key " + files.server_key + " from " + files.server_key_from +
        ") but no client key was given: pass --client-key FILE.key_secret, set $POLARCTL_CLIENT_KEY, or create " +
        (in.home_default.empty() ? std::string("~/.config/polarctl/client.key_secret") : in.home_default) +
        " with `polarctl keygen " +
        (in.home_default.empty() ? std::string("~/.config/polarctl/client")
                                 : in.home_default.substr(0, in.home_default.size() - 11)) +
        "` (README, 'Remote access')");
  }
  return std::optional<KeyFiles>(std::move(files));
}

std::string default_client_key_path() {
  const char *home = std::getenv("HOME");
  if (!home || !*home)
    return {};
  return std::string(home) + "/.config/polarctl/client.key_secret";
}

} // namespace polarctl
