#pragma once
// The [security] files of a config, loaded and checked: the server's secret key (parses,
// mode & 007 == 0) and the authorised keys (parse, not world-writable). Used at start, by
// `polard --check-config` and on every reload (the files may have changed with the paths
// the same). Safe from any thread.
#include <optional>

#include "config/daemon_config.h"
#include "core/status.h"
#include "security/authorized_keys.h"
#include "security/curve_keys.h"

namespace polar::security {

struct LoadedSecurity {
  CurveKeyPair server; // public and secret key
  AuthorizedKeys keys;
};

// nullopt: CURVE is off ([security] server_secret_key not set). An error names the key of
// [security], the file and what is wrong with it.
Result<std::optional<LoadedSecurity>> load_security(const SecurityConfig &config);

} // namespace polar::security
