#include "config/config_checks.h"

#include <algorithm>
#include <arpa/inet.h>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <ifaddrs.h>
#include <netdb.h>
#include <netinet/in.h>
#include <optional>
#include <string>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "core/input_file.h"
#include "demosaic/demosaic_factory.h"
#include "demosaic/pfadn/model_file.h"

namespace polar {
namespace {

// The IPv4 address `host` names as ZeroMQ resolves a bind address: a numeric address
// (getaddrinfo with AI_NUMERICHOST, so "127.1" is 127.0.0.1), else an interface's name.
// Empty when it names neither.
std::optional<in_addr> bind_address(const std::string &host) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_flags = AI_NUMERICHOST | AI_PASSIVE;
  addrinfo *found = nullptr;
  if (::getaddrinfo(host.c_str(), nullptr, &hints, &found) == 0 && found) {
    const in_addr a = reinterpret_cast<const sockaddr_in *>(found->ai_addr)->sin_addr;
    ::freeaddrinfo(found);
    return a;
  }
  ifaddrs *ifs = nullptr;
  if (::getifaddrs(&ifs) != 0)
    return std::nullopt;
  std::optional<in_addr> out;
  for (const ifaddrs *i = ifs; i && !out; i = i->ifa_next)
    if (i->ifa_name && host == i->ifa_name && i->ifa_addr && i->ifa_addr->sa_family == AF_INET)
      out = reinterpret_cast<const sockaddr_in *>(i->ifa_addr)->sin_addr;
  ::freeifaddrs(ifs);
  return out;
}

std::string address_text(in_addr a) {
  char text[INET_ADDRSTRLEN] = "";
  ::inet_ntop(AF_INET, &a, text, sizeof text);
  return text;
}

// Binds a TCP socket as ZeroMQ does (SO_REUSEADDR) and closes it; 0 or the errno.
int try_bind(in_addr address, std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0)
    return errno;
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr = address;
  sa.sin_port = htons(port);
  int error = 0;
  if (::bind(fd, reinterpret_cast<const sockaddr *>(&sa), sizeof sa) != 0)
    error = errno;
  else if (::listen(fd, 1) != 0)
    error = errno;
  ::close(fd);
  return error;
}

Status check_tcp(const std::string &key, const std::string &endpoint, const EnvironmentCheckOptions &options) {
  const std::string address = endpoint.substr(6);
  const auto colon = address.rfind(':');
  const std::string host = address.substr(0, colon), port = address.substr(colon + 1);
  const auto bad = [&](const std::string &why) {
    return Status::error(key + " = '" + endpoint + "': " + why);
  };
  in_addr a{};
  if (host == "*") {
    a.s_addr = htonl(INADDR_ANY);
  } else if (auto found = bind_address(host)) {
    a = *found;
  } else {
    return bad("host '" + host +
               "' is neither '*', an IPv4 address nor a network interface of this host; ZeroMQ does not look "
               "host names up when binding (for localhost use 127.0.0.1)");
  }
  // Port 0 first: is the address one of this host's?
  if (const int e = try_bind(a, 0); e != 0)
    return bad("cannot bind address " + address_text(a) + ": " + std::strerror(e) +
               (e == EADDRNOTAVAIL ? " (not an address of this host)" : ""));
  if (options.check_ports && port != "*" && port != "0") {
    const int e = try_bind(a, std::uint16_t(std::stoi(port)));
    if (e != 0)
      return bad("cannot bind port " + port + ": " + std::strerror(e) +
                 (e == EADDRINUSE ? " (another process listens on it)" : ""));
  }
  return {};
}

Status check_ipc(const std::string &key, const std::string &endpoint) {
  const std::string path = endpoint.substr(6);
  // Empty: the syntax check refuses it; '*': a name ZeroMQ makes up; '@': the abstract namespace.
  if (path.empty() || path == "*" || path.front() == '@')
    return {};
  const auto bad = [&](const std::string &why) {
    return Status::error(key + " = '" + endpoint + "': " + why);
  };
  if (path.size() >= sizeof(sockaddr_un::sun_path))
    return bad("the path is " + std::to_string(path.size()) + " bytes; a socket path has at most " +
               std::to_string(sizeof(sockaddr_un::sun_path) - 1));
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty())
    dir = ".";
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0)
    return bad("directory '" + dir + "': " + std::strerror(errno) + "; the socket's directory must exist");
  if (!S_ISDIR(st.st_mode))
    return bad("'" + dir + "' is not a directory; the socket's directory must exist");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    return bad("directory '" + dir + "': " + std::strerror(errno) + "; polard creates the socket there");
  return {};
}

Status check_endpoint(const std::string &key, const std::string &endpoint, const EnvironmentCheckOptions &options) {
  if (endpoint.rfind("tcp://", 0) == 0)
    return check_tcp(key, endpoint, options);
  if (endpoint.rfind("ipc://", 0) == 0)
    return check_ipc(key, endpoint);
  return {}; // inproc: nothing outside the process
}

} // namespace

Status check_http_remote_access(const DaemonConfig &config) {
  const HttpConfig &http = config.http;
  if (config.security.allow_insecure_remote || !http.enabled() || http_endpoint_is_loopback(http.endpoint) ||
      http_secured(http))
    return {};
  return Status::error(config.source + ": [http] endpoint=" + http.endpoint +
                       " can be reached from other machines without " +
                       (http.tls_certificate.empty() ? std::string("TLS") : std::string("a token")) +
                       ": anyone there could watch the camera and read its status. Set [http] tls_certificate "
                       "and tls_key (HTTPS) and token_file (every request then needs the token; docs/web.md), "
                       "bind 127.0.0.1, or set [security] allow_insecure_remote = true to serve without them.");
}

Status check_remote_access(const DaemonConfig &config) {
  if (config.security.allow_insecure_remote)
    return {};
  const auto remote = first_unprotected_endpoint(config);
  if (!remote)
    return {};
  if (remote->first == "http")
    return check_http_remote_access(config);
  return Status::error(config.source + ": [" + remote->first + "] endpoint=" + remote->second +
                       " can be reached from other machines and [security] server_secret_key is not set: anyone "
                       "there could read every frame (and, on [control], change the camera). Generate keys with "
                       "`polarctl keygen /etc/polard/keys/server`, set [security] server_secret_key and "
                       "authorized_keys (README, 'Remote access'), or set [security] allow_insecure_remote = true "
                       "to serve without authentication.");
}

Status check_record_directory(const std::string &directory) {
  if (directory.empty())
    return {};
  const auto bad = [&](const std::string &why) {
    return Status::error("[record] directory = '" + directory + "': " + why +
                         "; accepted: an existing directory polard may write to");
  };
  struct stat st {};
  if (::stat(directory.c_str(), &st) != 0)
    return bad(std::strerror(errno));
  if (!S_ISDIR(st.st_mode))
    return bad("not a directory");
  if (::access(directory.c_str(), W_OK | X_OK) != 0)
    return bad(std::string("not writable: ") + std::strerror(errno));
  return {};
}

namespace {

// A file of [http] (certificate, key, token): opened as config files are (regular, without
// blocking), with its mode; `what` names it in messages.
struct HttpFile {
  std::string text;
  mode_t mode = 0;
};

Result<HttpFile> read_http_file(const char *key, const std::string &path, std::uint64_t max_bytes) {
  auto file = InputFile::open(path, std::string("[http] ") + key);
  if (!file.ok())
    return file.status();
  struct stat st {};
  if (::fstat(file->fd(), &st) != 0)
    return Status::error(file->name() + ": " + std::strerror(errno));
  auto bytes = file->read_all(max_bytes);
  if (!bytes.ok())
    return bytes.status();
  return HttpFile{std::string(bytes->begin(), bytes->end()), st.st_mode};
}

std::string mode_text(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", unsigned(mode & 07777));
  return text;
}

Status check_private_mode(const char *key, const std::string &path, mode_t mode) {
  if (mode & 007)
    return Status::error(std::string("[http] ") + key + " = '" + path + "' has mode " + mode_text(mode) +
                         ": it must not be readable or writable by others (run `chmod 600 " + path + "`)");
  return {};
}

// The address HOST:PORT binds, as the web server resolves it (getaddrinfo, the first
// address), and whether it can be bound (port 0, or the port with check_ports).
Status check_http_endpoint(const std::string &endpoint, const EnvironmentCheckOptions &options) {
  const auto colon = endpoint.rfind(':');
  std::string host = endpoint.substr(0, colon);
  const std::string port = endpoint.substr(colon + 1);
  if (host.size() > 2 && host.front() == '[')
    host = host.substr(1, host.size() - 2);
  const auto bad = [&](const std::string &why) {
    return Status::error("[http] endpoint = '" + endpoint + "': " + why);
  };
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_ADDRCONFIG;
  addrinfo *found = nullptr;
  if (const int e = ::getaddrinfo(host.c_str(), nullptr, &hints, &found); e != 0 || !found)
    return bad("host '" + host + "' does not resolve: " + (e ? ::gai_strerror(e) : "no address") +
               "; accepted: an address of this host (127.0.0.1, 0.0.0.0, [::1]) or a name resolving to one");
  sockaddr_storage address{};
  std::memcpy(&address, found->ai_addr, found->ai_addrlen);
  const socklen_t length = found->ai_addrlen;
  ::freeaddrinfo(found);
  const auto try_port = [&](std::uint16_t p) {
    if (address.ss_family == AF_INET)
      reinterpret_cast<sockaddr_in &>(address).sin_port = htons(p);
    else
      reinterpret_cast<sockaddr_in6 &>(address).sin6_port = htons(p);
    const int fd = ::socket(address.ss_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
      return errno;
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    int error = 0;
    if (::bind(fd, reinterpret_cast<const sockaddr *>(&address), length) != 0 || ::listen(fd, 1) != 0)
      error = errno;
    ::close(fd);
    return error;
  };
  if (const int e = try_port(0); e != 0)
    return bad("cannot bind host '" + host + "': " + std::strerror(e) +
               (e == EADDRNOTAVAIL ? " (not an address of this host)" : ""));
  if (options.check_ports && port != "0")
    if (const int e = try_port(std::uint16_t(std::stoi(port))); e != 0)
      return bad("cannot bind port " + port + ": " + std::strerror(e) +
                 (e == EADDRINUSE ? " (another process listens on it)" : ""));
  return {};
}

bool contains(const std::string &text, const char *what) { return text.find(what) != std::string::npos; }

} // namespace

Result<std::string> read_http_token(const std::string &path) {
  auto file = read_http_file("token_file", path, 4096 + 2);
  if (!file.ok())
    return file.status();
  if (auto s = check_private_mode("token_file", path, file->mode); !s.ok())
    return s;
  std::string token = file->text;
  if (token.ends_with("\r\n"))
    token.resize(token.size() - 2);
  else if (token.ends_with('\n'))
    token.pop_back();
  const bool printable = std::all_of(token.begin(), token.end(), [](char ch) { return ch > ' ' && ch < 0x7f; });
  if (!printable || token.size() < 32 || token.size() > 4096)
    return Status::error("[http] token_file = '" + path +
                         "': expected one line of 32 to 4096 printable ASCII characters without blanks (" +
                         (printable ? std::to_string(token.size()) + " characters"
                                    : std::string("a blank, a control character or a second line")) +
                         "); e.g. `head -c 32 /dev/urandom | base64 > " + path + "`");
  return token;
}

Status check_http(const HttpConfig &http, const EnvironmentCheckOptions &options) {
  if (!http.enabled())
    return {};
  if (auto s = check_http_endpoint(http.endpoint, options); !s.ok())
    return s;
  if (!http.tls_certificate.empty()) {
    auto cert = read_http_file("tls_certificate", http.tls_certificate, 1 << 20);
    if (!cert.ok())
      return cert.status();
    if (!contains(cert->text, "-----BEGIN CERTIFICATE-----"))
      return Status::error("[http] tls_certificate = '" + http.tls_certificate +
                           "': no PEM certificate ('-----BEGIN CERTIFICATE-----'); accepted: a PEM certificate "
                           "(chain) file");
    auto key = read_http_file("tls_key", http.tls_key, 1 << 20);
    if (!key.ok())
      return key.status();
    if (!contains(key->text, "-----BEGIN") || !contains(key->text, "PRIVATE KEY-----"))
      return Status::error("[http] tls_key = '" + http.tls_key +
                           "': no PEM private key ('-----BEGIN ... PRIVATE KEY-----'); accepted: the PEM private "
                           "key of tls_certificate");
    if (auto s = check_private_mode("tls_key", http.tls_key, key->mode); !s.ok())
      return s;
  }
  if (!http.token_file.empty())
    if (auto token = read_http_token(http.token_file); !token.ok())
      return token.status();
  return {};
}

Status check_daemon_environment(const DaemonConfig &config, const EnvironmentCheckOptions &options) {
  const std::string &source = config.source;
  for (const auto &e : config.publish.endpoints)
    if (auto s = check_endpoint("[publish] endpoint", e, options); !s.ok())
      return Status::error(source + ": " + s.message());
  if (auto s = check_endpoint("[control] endpoint", config.control.endpoint, options); !s.ok())
    return Status::error(source + ": " + s.message());
  if (auto s = check_http(config.http, options); !s.ok())
    return Status::error(source + ": " + s.message());
  if (auto s = check_remote_access(config); !s.ok())
    return s;
  if (auto s = check_record_directory(config.record.directory); !s.ok())
    return Status::error(source + ": " + s.message());
  if (config.demosaic.method == "pfadn") {
    const std::string path = config.demosaic.model.empty() ? default_model_path() : config.demosaic.model;
    auto model = pfadn::load_model_file(path);
    if (!model.ok())
      return Status::error(source + ": [demosaic] model = '" + config.demosaic.model + "'" +
                           (config.demosaic.model.empty() ? " (the shipped model " + path + ")" : "") + ": " +
                           model.message() + "; accepted: a readable polar.v1 model file");
  }
  return {};
}

} // namespace polar
