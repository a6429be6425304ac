#pragma once
// Which CURVE key files a polarctl command uses to talk to polard (README, "Remote access"):
//   server key (polard's public .key): --server-key FILE; with --serial, the public file
//     next to that config's [security] server_secret_key;
//   client key (this user's .key_secret): --client-key FILE, else $POLARCTL_CLIENT_KEY,
//     else ~/.config/polarctl/client.key_secret when that file exists.
// No server key at all means the NULL mechanism (a polard without [security]); then the
// client-key defaults are not used. A pure function of its inputs, so it has a unit test.
#include <optional>
#include <string>

#include "core/status.h"

namespace polarctl {

struct KeyFileInputs {
  std::string server_key_option;        // --server-key ("" if not given)
  std::string client_key_option;        // --client-key
  std::string config_server_secret_key; // [security] server_secret_key of --serial's config
  std::string config_path;              // that config file, for messages
  std::string client_key_env;           // $POLARCTL_CLIENT_KEY
  std::string home_default;             // ~/.config/polarctl/client.key_secret ("" if no $HOME)
  bool home_default_exists = false;
};

struct KeyFiles {
  std::string server_key;       // polard's public certificate
  std::string server_key_from;  // where that choice came from, for messages ("--server-key", "FILE [security] ...")
  std::string client_key;       // this client's secret certificate
  std::string client_key_from;  // "--client-key", "$POLARCTL_CLIENT_KEY" or the default path
};

// nullopt: the NULL mechanism. An error names the option that is missing or contradicts.
polar::Result<std::optional<KeyFiles>> choose_key_files(const KeyFileInputs &inputs);

// ~/.config/polarctl/client.key_secret from $HOME ("" when HOME is unset or empty).
std::string default_client_key_path();

} // namespace polarctl
