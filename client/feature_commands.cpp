// polarctl get / set: camera (GenICam) features through polard's control socket. Which
// features may be touched is the daemon's decision (its allow-list); its refusal, which
// names what is accepted, is shown as it is.
#include <iostream>

#include "commands.h"
#include "control_client.h"
#include "daemon_target.h"
#include "feature_value.h"
#include "views/json_text.h"

namespace polarctl {
namespace {

constexpr std::size_t kMaxNames = 64; // GetFeatureRequest limit (proto/README.md §4)

} // namespace

int get_command(Args args) {
  OptionParser p("polarctl get (--endpoint URL | --serial S) [--json] NAME...",
                 "Reads camera features by GenICam name (e.g. ExposureTime, Gain, PixelFormat): value,\n"
                 "unit, whether writable, bounds and enumeration entries. polard decides which names\n"
                 "are allowed; an unknown name fails the whole request and polard says which.");
  add_target_options(p);
  p.add_flag("json", "print the GetFeatureReply as JSON");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  const auto &names = p.positional();
  if (names.empty() || names.size() > kMaxNames)
    return p.usage_error("give 1 to " + std::to_string(kMaxNames) + " feature NAMEs (got " +
                         std::to_string(names.size()) + ")");
  auto target = parse_target(p);
  if (!target)
    return 2;
  auto request = new_request("get");
  for (const auto &n : names)
    request.mutable_get_feature()->add_names(n);
  auto reply = ask_daemon(*target, request, "get");
  if (!reply)
    return 1;
  if (p.has("json")) {
    std::cout << polar::views::json_of(reply->reply.get_feature());
    return 0;
  }
  for (const auto &f : reply->reply.get_feature().features())
    std::cout << feature_line(f) << "\n";
  return 0;
}

int set_command(Args args) {
  OptionParser p("polarctl set (--endpoint URL | --serial S) [--type T] [--json] NAME VALUE",
                 "Sets one camera feature on the running camera and prints it as read back (devices\n"
                 "round to their increment). Not persisted: a reload or reconnect re-applies the config.\n"
                 "VALUE is typed as the proto documents: true/false -> bool, a whole number -> int\n"
                 "(also accepted for float features), another number -> float, else a string\n"
                 "(enumeration entries such as Mono12p); --type forces one.");
  add_target_options(p);
  p.add_value("type", "T", std::string("type of VALUE: ") + kValueTypeNames, "auto");
  p.add_flag("json", "print the SetFeatureReply as JSON");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (p.positional().size() != 2)
    return p.usage_error("give exactly NAME and VALUE (got " + std::to_string(p.positional().size()) + " arguments)");
  const auto type = parse_value_type(*p.value("type"));
  if (!type)
    return p.usage_error("--type '" + *p.value("type") + "' is not one of " + kValueTypeNames);
  std::string error;
  auto value = parse_feature_value(p.positional()[1], *type, error);
  if (!value)
    return p.usage_error(error);
  auto target = parse_target(p);
  if (!target)
    return 2;
  auto request = new_request("set");
  request.mutable_set_feature()->set_name(p.positional()[0]);
  *request.mutable_set_feature()->mutable_value() = *value;
  auto reply = ask_daemon(*target, request, "set");
  if (!reply)
    return 1;
  if (p.has("json"))
    std::cout << polar::views::json_of(reply->reply.set_feature());
  else
    std::cout << feature_line(reply->reply.set_feature().feature()) << "\n";
  return 0;
}

} // namespace polarctl
