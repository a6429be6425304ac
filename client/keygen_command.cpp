// polarctl keygen: a CURVE key pair for polard (the server) or for a client, in the zcert
// files polard and pyzmq read, and the authorised-keys line that grants it access.
#include <filesystem>
#include <iostream>
#include <pwd.h>
#include <unistd.h>

#include "commands.h"
#include "option_parser.h"
#include "security/authorized_keys.h"
#include "security/curve_keys.h"

namespace polarctl {
namespace {

namespace fs = std::filesystem;

// USER@HOST with every character an authorised-keys name does not accept made '-'.
std::string default_key_name() {
  std::string user;
  if (const passwd *pw = ::getpwuid(::geteuid()))
    user = pw->pw_name;
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  std::string name = (user.empty() ? "user" : user) + "@" + (host[0] ? host : "host");
  for (char &c : name)
    if (!polar::security::valid_key_name(std::string_view(&c, 1)))
      c = '-';
  if (name.size() > polar::security::kMaxKeyNameLength)
    name.resize(polar::security::kMaxKeyNameLength);
  return name;
}

} // namespace

int keygen_command(Args args) {
  OptionParser p("polarctl keygen PREFIX [--force] [--role R] [--name N]",
                 "Generates a CURVE key pair: PREFIX.key (public, mode 644: give it to whoever needs it)\n"
                 "and PREFIX.key_secret (secret, mode 600: never leaves this account). For polard:\n"
                 "  polarctl keygen /etc/polard/keys/server   (then [security] server_secret_key)\n"
                 "for this user (the default client key of every polarctl command):\n"
                 "  polarctl keygen ~/.config/polarctl/client\n"
                 "Prints the public key and the line that grants it access in polard's [security]\n"
                 "authorized_keys (README, 'Remote access'). Existing files are never replaced\n"
                 "without --force.");
  p.add_flag("force", "replace existing PREFIX.key / PREFIX.key_secret");
  p.add_value("role", "R", "role in the printed authorised-keys line: subscribe, read or control", "read");
  p.add_value("name", "N", "name in the printed authorised-keys line, 1-64 of [A-Za-z0-9._@-] (default: USER@HOST)");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (p.positional().size() != 1)
    return p.usage_error("give exactly one PREFIX (got " + std::to_string(p.positional().size()) + " arguments)");
  const std::string prefix = p.positional().front();
  if (prefix.empty() || prefix.ends_with("/"))
    return p.usage_error("PREFIX '" + prefix +
                         "' names a directory: give DIR/NAME (writes DIR/NAME.key and DIR/NAME.key_secret)");
  if (prefix.ends_with(".key") || prefix.ends_with(".key_secret"))
    return p.usage_error("PREFIX '" + prefix + "' ends in .key or .key_secret: give the name without it (" +
                         prefix.substr(0, prefix.rfind(".key")) + ")");
  const auto role = polar::security::parse_role(*p.value("role"));
  if (!role)
    return p.usage_error("--role '" + *p.value("role") + "' is not one of subscribe, read, control");
  const std::string name = p.value("name").value_or(default_key_name());
  if (!polar::security::valid_key_name(name))
    return p.usage_error("--name '" + name + "' is not 1-64 characters of [A-Za-z0-9._@-]");

  const fs::path parent = fs::path(prefix).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::exists(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) {
      std::cerr << "polarctl keygen: cannot create the directory '" << parent.string() << "': " << ec.message() << "\n";
      return 1;
    }
  }
  auto keys = polar::security::generate_key_pair();
  if (!keys.ok()) {
    std::cerr << "polarctl keygen: " << keys.message() << "\n";
    return 1;
  }
  if (auto written = polar::security::write_key_pair(prefix, *keys, p.has("force")); !written.ok()) {
    std::cerr << "polarctl keygen: " << written.message() << "\n";
    return 1;
  }
  std::string role_column(polar::security::role_name(*role));
  role_column.resize(std::max<std::size_t>(role_column.size() + 1, 12), ' ');
  std::cout << "wrote " << prefix << ".key (public, mode 644) and " << prefix << ".key_secret (secret, mode 600)\n"
            << "public key  " << keys->public_z85 << "\n"
            << "to grant it access, add this line to polard's [security] authorized_keys and reload polard\n"
            << "(a server's own key needs no line; give its .key to the clients as --server-key):\n"
            << role_column << keys->public_z85 << "   " << name << "\n";
  return 0;
}

} // namespace polarctl
