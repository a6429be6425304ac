#pragma once
// Who may read polard's HTTP endpoint ([http]; docs/web.md, "Access"): the token every
// request must carry when [http] token_file is set, the TLS certificate when
// tls_certificate is, and the non-loopback rule (a non-loopback endpoint needs both, or
// [security] allow_insecure_remote = true), checked once at start.
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <gio/gio.h>

#include "camera/gobject_ptr.h"
#include "config/daemon_config.h"
#include "core/status.h"

namespace polar::web {

// One reference of a GObject (GTlsCertificate, SoupServer, ...): the owner the camera layer
// uses for Aravis' objects.
using camera::GObjectPtr;
using camera::GObjectUnref;

// Whether a and b are equal, in a time that depends on their lengths only (a token
// compared byte by byte with an early exit would tell a client how much of it was right).
bool equal_in_constant_time(std::string_view a, std::string_view b);

// The token of an "Authorization" header value "Bearer T" (the scheme case-insensitive,
// blanks around T ignored); nullopt for another scheme or none.
std::optional<std::string_view> bearer_token(std::string_view authorization);

class AccessPolicy {
public:
  // The non-loopback rule (config/config_checks.h check_remote_access, for [http]), the
  // token file (read_http_token) and the certificate with its key
  // (g_tls_certificate_new_from_files, after check_http's file checks). Errors name the key.
  static Result<AccessPolicy> load(const DaemonConfig &config);

  bool token_required() const { return !token_.empty(); }
  bool tls() const { return certificate_ != nullptr; }
  GTlsCertificate *certificate() const { return certificate_.get(); }

  // Whether a request may pass: no token configured, or the "Authorization" header (may be
  // null) is "Bearer <token>", or the ?token= query value is the token.
  bool allows(const char *authorization, const std::optional<std::string> &query_token) const;

private:
  std::string token_;
  std::shared_ptr<GTlsCertificate> certificate_; // shared: the policy is copied, the certificate is not
};

} // namespace polar::web
