#include "web/access_policy.h"

#include <algorithm>
#include <cctype>

#include "config/config_checks.h"

namespace polar::web {

bool equal_in_constant_time(std::string_view a, std::string_view b) {
  // Every byte of the longer one is looked at; the difference is OR-ed, never branched on.
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char difference = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    difference |= static_cast<unsigned char>(x ^ y);
  }
  return difference == 0;
}

std::optional<std::string_view> bearer_token(std::string_view authorization) {
  constexpr std::string_view scheme = "bearer";
  auto blank = [](char ch) { return ch == ' ' || ch == '\t'; };
  while (!authorization.empty() && blank(authorization.front()))
    authorization.remove_prefix(1);
  if (authorization.size() <= scheme.size() || !blank(authorization[scheme.size()]))
    return std::nullopt;
  for (std::size_t i = 0; i < scheme.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != scheme[i])
      return std::nullopt;
  std::string_view token = authorization.substr(scheme.size());
  while (!token.empty() && blank(token.front()))
    token.remove_prefix(1);
  while (!token.empty() && blank(token.back()))
    token.remove_suffix(1);
  return token;
}

Result<AccessPolicy> AccessPolicy::load(const DaemonConfig &config) {
  const HttpConfig &http = config.http;
  if (auto s = check_http_remote_access(config); !s.ok())
    return s;
  if (auto s = check_http(http); !s.ok())
    return s;
  AccessPolicy policy;
  if (!http.token_file.empty()) {
    auto token = read_http_token(http.token_file);
    if (!token.ok())
      return token.status();
    policy.token_ = std::move(*token);
  }
  if (!http.tls_certificate.empty()) {
    GError *error = nullptr;
    GTlsCertificate *certificate =
        g_tls_certificate_new_from_files(http.tls_certificate.c_str(), http.tls_key.c_str(), &error);
    if (!certificate) {
      std::string message = "[http] tls_certificate = '" + http.tls_certificate + "', tls_key = '" + http.tls_key +
                            "': " + (error ? error->message : "cannot be loaded") +
                            "; accepted: a PEM certificate (chain) and its PEM private key";
      g_clear_error(&error);
      return Status::error(message);
    }
    policy.certificate_.reset(certificate, GObjectUnref{});
  }
  return policy;
}

bool AccessPolicy::allows(const char *authorization, const std::optional<std::string> &query_token) const {
  if (token_.empty())
    return true;
  bool ok = false;
  if (authorization)
    if (auto token = bearer_token(authorization))
      ok |= equal_in_constant_time(*token, token_);
  if (query_token)
    ok |= equal_in_constant_time(*query_token, token_);
  return ok;
}

} // namespace polar::web
