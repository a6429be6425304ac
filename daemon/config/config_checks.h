#pragma once
// The checks of a parsed config against this machine, short of touching the camera: what
// polard's start-up needs beyond valid key values. polard runs check_daemon_environment()
// before it starts and `polard --check-config` runs the same function, so a config that
// passes the check does not fail at start for any of these reasons:
//   - every tcp endpoint's host is '*', an IPv4 address of this host or the name of one of
//     its network interfaces (ZeroMQ binds do not look host names up: "localhost" fails);
//   - every ipc endpoint's directory exists and is writable, and the path fits a socket
//     address (107 bytes);
//   - with method = pfadn, the model file (or the shipped default) is read and validated
//     with the model-file loader (demosaic/pfadn/model_file.h);
//   - an endpoint that is not loopback (endpoint_is_loopback(): '*', 0.0.0.0, an interface
//     address) is served only with CURVE ([security] server_secret_key) or with
//     [security] allow_insecure_remote = true (check_remote_access());
//   - [http], when set: the endpoint's host, the TLS files and the token file (check_http());
//   - [record] directory, when set, is an existing directory this process may write to
//     (check_record_directory());
//   - optionally (check_ports), every tcp port is free to bind.
// The error names the key, the value and what is accepted.
#include "config/daemon_config.h"
#include "core/status.h"

namespace polar {

struct EnvironmentCheckOptions {
  bool check_ports = false; // also bind each tcp endpoint's port (and release it)
};

// The non-loopback rule alone: refuses a [publish] or [control] endpoint that other machines
// can reach when CURVE is off, and an [http] one without TLS and a token ([http]
// tls_certificate, tls_key, token_file), unless allow_insecure_remote is set; says how to fix it.
Status check_remote_access(const DaemonConfig &config);

// The rule for [http] alone: a non-loopback [http] endpoint needs tls_certificate, tls_key
// and token_file, or allow_insecure_remote (the web server checks it at its start too).
Status check_http_remote_access(const DaemonConfig &config);

// [record] directory (empty: nothing to check): exists, is a directory, is writable; the
// error names the key, the value and why.
Status check_record_directory(const std::string &directory);

// [http] (nothing when it is off): the endpoint's host resolves to an address of this host
// (and, with check_ports, its port is free); tls_certificate and tls_key are readable PEM
// files (a certificate, a private key), the key not readable or writable by others;
// token_file holds a token (read_http_token()). The non-loopback rule is check_remote_access()'s.
Status check_http(const HttpConfig &http, const EnvironmentCheckOptions &options = {});

// The bearer token of [http] token_file: a regular file (opened without blocking, at most
// 4 KiB), not readable or writable by others, holding one line of 32 to 4096 printable
// ASCII characters without blanks (a final newline allowed). Errors name the key, the file
// and the fix.
Result<std::string> read_http_token(const std::string &path);

Status check_daemon_environment(const DaemonConfig &config, const EnvironmentCheckOptions &options = {});

} // namespace polar
