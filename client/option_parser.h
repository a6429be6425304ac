#pragma once
// Small, strict command-line parser shared by the polarctl subcommands: every flag is
// declared with its help text, unknown flags and missing values are usage errors that
// name the flag, and --help prints the generated usage.
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "commands.h"

namespace polarctl {

class OptionParser {
public:
  OptionParser(std::string usage_line, std::string description)
      : usage_(std::move(usage_line)), description_(std::move(description)) {}

  // A flag taking a value ("--output-dir D"); `metavar` names the value in the help.
  void add_value(std::string name, std::string metavar, std::string help, std::optional<std::string> fallback = {});
  // A boolean flag ("--json").
  void add_flag(std::string name, std::string help);
  // A short spelling of a declared flag ("-o" for "output-dir"), shown in the help.
  void add_alias(std::string short_name, std::string name);

  enum class Outcome { Ok, Help, UsageError };
  // On UsageError, error() holds the message; positional arguments are collected in order.
  Outcome parse(Args args);

  bool has(const std::string &name) const;
  std::optional<std::string> value(const std::string &name) const;
  // Every value a repeatable flag was given, in order ("--endpoint A --endpoint B"); value()
  // is the last of them. Empty when the flag was not given (its fallback is not included).
  std::vector<std::string> values(const std::string &name) const;
  const std::vector<std::string> &positional() const { return positional_; }
  const std::string &error() const { return error_; }
  std::string help() const;

  // Prints help to stdout (Help → 0) or the error and a hint to stderr (UsageError → 2).
  int finish(Outcome outcome) const;
  // A usage error found after parsing: prints `message`, the usage line and a hint; returns 2.
  int usage_error(const std::string &message) const;
  // Converts a value to a number; an error message names the flag and the accepted range.
  std::optional<long> integer(const std::string &name, long min, long max, std::string &error) const;
  std::optional<double> real(const std::string &name, double min, double max, std::string &error) const;

private:
  struct Spec {
    std::string name, metavar, help;
    bool takes_value;
    std::optional<std::string> fallback;
  };
  const Spec *find(std::string_view name) const;

  std::string usage_, description_;
  std::vector<Spec> specs_;
  std::map<std::string, std::string, std::less<>> aliases_; // "-o" -> "output-dir"
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> all_values_; // every occurrence of a value flag
  std::vector<std::string> positional_;
  std::string error_;
};

} // namespace polarctl
