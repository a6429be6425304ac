#include "config/config_checks.h"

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

Status check_remote_access(const DaemonConfig &config) {
  if (config.security.curve() || config.security.allow_insecure_remote)
    return {};
  const auto remote = first_remote_endpoint(config);
  if (!remote)
    return {};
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

Status check_daemon_environment(const DaemonConfig &config, const EnvironmentCheckOptions &options) {
  const std::string &source = config.source;
  for (const auto &e : config.publish.endpoints)
    if (auto s = check_endpoint("[publish] endpoint", e, options); !s.ok())
      return Status::error(source + ": " + s.message());
  if (auto s = check_endpoint("[control] endpoint", config.control.endpoint, options); !s.ok())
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
