#include "option_parser.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace polarctl {

void OptionParser::add_value(std::string name, std::string metavar, std::string help,
                             std::optional<std::string> fallback) {
  specs_.push_back({std::move(name), std::move(metavar), std::move(help), true, std::move(fallback)});
}

void OptionParser::add_flag(std::string name, std::string help) {
  specs_.push_back({std::move(name), {}, std::move(help), false, {}});
}

void OptionParser::add_alias(std::string short_name, std::string name) {
  aliases_.insert_or_assign(std::move(short_name), std::move(name));
}

const OptionParser::Spec *OptionParser::find(std::string_view name) const {
  for (const auto &s : specs_)
    if (s.name == name)
      return &s;
  return nullptr;
}

OptionParser::Outcome OptionParser::parse(Args args) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view arg = args[i];
    if (arg == "--help" || arg == "-h")
      return Outcome::Help;
    std::string expanded;
    if (auto alias = aliases_.find(arg); alias != aliases_.end()) {
      expanded = "--" + alias->second;
      arg = expanded;
    }
    if (!arg.starts_with("--") || arg == "--") {
      positional_.emplace_back(arg);
      continue;
    }
    std::string name(arg.substr(2));
    std::optional<std::string> inline_value;
    if (auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name.resize(eq);
    }
    const Spec *spec = find(name);
    if (!spec) {
      error_ = "unknown option --" + name;
      return Outcome::UsageError;
    }
    if (!spec->takes_value) {
      if (inline_value) {
        error_ = "option --" + name + " takes no value";
        return Outcome::UsageError;
      }
      values_.insert_or_assign(name, std::string(1, '1')); // (GCC 12 -Wrestrict false positive on = "1")
      continue;
    }
    if (inline_value) {
      values_[name] = *inline_value;
    } else if (i + 1 < args.size()) {
      values_[name] = std::string(args[++i]);
    } else {
      error_ = "option --" + name + " needs a value (" + spec->metavar + ")";
      return Outcome::UsageError;
    }
    all_values_[name].push_back(values_[name]);
  }
  return Outcome::Ok;
}

bool OptionParser::has(const std::string &name) const { return values_.count(name) != 0; }

std::optional<std::string> OptionParser::value(const std::string &name) const {
  if (auto it = values_.find(name); it != values_.end())
    return it->second;
  if (const Spec *s = find(name))
    return s->fallback;
  return std::nullopt;
}

std::vector<std::string> OptionParser::values(const std::string &name) const {
  if (auto it = all_values_.find(name); it != all_values_.end())
    return it->second;
  return {};
}

std::string OptionParser::help() const {
  std::string out = "usage: " + usage_ + "\n\n" + description_ + "\n\noptions:\n";
  for (const auto &s : specs_) {
    std::string left = "  --" + s.name + (s.takes_value ? " " + s.metavar : "");
    for (const auto &[short_name, long_name] : aliases_)
      if (long_name == s.name)
        left = "  " + short_name + ", " + left.substr(2);
    if (left.size() < 28)
      left.resize(28, ' ');
    else
      left += "\n" + std::string(28, ' ');
    out += left + s.help;
    if (s.fallback)
      out += " (default: " + *s.fallback + ")";
    out += "\n";
  }
  out += "  --help                    show this help\n";
  return out;
}

int OptionParser::finish(Outcome outcome) const {
  if (outcome == Outcome::Help) {
    std::cout << help();
    return 0;
  }
  return usage_error(error_);
}

int OptionParser::usage_error(const std::string &message) const {
  std::cerr << "polarctl: " << message << "\nusage: " << usage_ << "\n(run with --help for all options)\n";
  return 2;
}

std::optional<long> OptionParser::integer(const std::string &name, long min, long max, std::string &error) const {
  const auto text = value(name);
  if (!text)
    return std::nullopt;
  errno = 0;
  char *end = nullptr;
  const long v = std::strtol(text->c_str(), &end, 10);
  if (text->empty() || *end || errno || v < min || v > max) {
    error = "--" + name + " '" + *text + "' is not an integer in [" + std::to_string(min) + ", " +
            std::to_string(max) + "]";
    return std::nullopt;
  }
  return v;
}

std::optional<double> OptionParser::real(const std::string &name, double min, double max, std::string &error) const {
  const auto text = value(name);
  if (!text)
    return std::nullopt;
  errno = 0;
  char *end = nullptr;
  const double v = std::strtod(text->c_str(), &end);
  if (text->empty() || *end || errno || !std::isfinite(v) || v < min || v > max) {
    char range[64];
    std::snprintf(range, sizeof range, "[%g, %g]", min, max);
    error = "--" + name + " '" + *text + "' is not a number in " + range;
    return std::nullopt;
  }
  return v;
}

} // namespace polarctl
