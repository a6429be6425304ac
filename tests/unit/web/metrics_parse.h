#pragma once
// A strict reader of the Prometheus text format 0.0.4 as polard writes it (metrics tests):
// every line is HELP, TYPE or a sample `name{labels} value`; anything else is an error
// naming the line. Label values are unescaped (\\, \", \n).
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace polar::web::test {

struct MetricSample {
  std::string name;
  std::map<std::string, std::string> labels;
  std::string value; // as written
  std::string family; // the TYPE line it follows
};

struct MetricFamily {
  std::string name, type, help;
};

struct ParsedMetrics {
  std::vector<MetricFamily> families; // in order
  std::vector<MetricSample> samples;
  std::vector<std::string> errors;    // one per bad line

  const MetricFamily *family(const std::string &name) const {
    for (const auto &f : families)
      if (f.name == name)
        return &f;
    return nullptr;
  }
  // The samples called `name` whose labels include every one of `with`.
  std::vector<MetricSample> find(const std::string &name, const std::map<std::string, std::string> &with = {}) const {
    std::vector<MetricSample> out;
    for (const auto &s : samples) {
      if (s.name != name)
        continue;
      bool all = true;
      for (const auto &[k, v] : with)
        if (auto it = s.labels.find(k); it == s.labels.end() || it->second != v)
          all = false;
      if (all)
        out.push_back(s);
    }
    return out;
  }
  std::optional<std::string> value(const std::string &name, const std::map<std::string, std::string> &with = {}) const {
    auto found = find(name, with);
    if (found.size() != 1)
      return std::nullopt;
    return found[0].value;
  }
};

inline bool parse_labels(const std::string &text, std::map<std::string, std::string> &labels) {
  static const std::regex name_re("[a-zA-Z_][a-zA-Z0-9_]*");
  std::size_t i = 0;
  while (i < text.size()) {
    const auto eq = text.find('=', i);
    if (eq == std::string::npos || eq + 1 >= text.size() || text[eq + 1] != '"')
      return false;
    const std::string key = text.substr(i, eq - i);
    if (!std::regex_match(key, name_re) || labels.count(key))
      return false;
    std::string value;
    std::size_t j = eq + 2;
    for (; j < text.size() && text[j] != '"'; ++j) {
      if (text[j] == '\n')
        return false;
      if (text[j] != '\\') {
        value += text[j];
        continue;
      }
      if (++j >= text.size())
        return false;
      if (text[j] == '\\' || text[j] == '"')
        value += text[j];
      else if (text[j] == 'n')
        value += '\n';
      else
        return false;
    }
    if (j >= text.size())
      return false;
    labels[key] = value;
    i = j + 1;
    if (i < text.size()) {
      if (text[i] != ',')
        return false;
      ++i;
    }
  }
  return true;
}

inline ParsedMetrics parse_metrics(const std::string &text) {
  static const std::regex help_re("# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) (.+)");
  static const std::regex type_re("# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram|summary|untyped)");
  static const std::regex sample_re("([a-zA-Z_:][a-zA-Z0-9_:]*)\\{(.*)\\} (\\S+)");
  static const std::regex value_re("[-+]?([0-9]+(\\.[0-9]*)?|\\.[0-9]+)([eE][-+]?[0-9]+)?|[+-]Inf|NaN");
  ParsedMetrics out;
  if (!text.empty() && text.back() != '\n')
    out.errors.push_back("the text does not end with a line feed");
  std::istringstream in(text);
  std::string line, help_name, help_text;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string where = "line " + std::to_string(n) + " '" + line + "': ";
    std::smatch m;
    if (std::regex_match(line, m, help_re)) {
      help_name = m[1];
      help_text = m[2];
    } else if (std::regex_match(line, m, type_re)) {
      if (m[1] != help_name)
        out.errors.push_back(where + "TYPE without the HELP line of its family before it");
      out.families.push_back({m[1], m[2], help_name == m[1] ? help_text : ""});
    } else if (std::regex_match(line, m, sample_re)) {
      MetricSample s;
      s.name = m[1];
      s.value = m[3];
      s.family = out.families.empty() ? "" : out.families.back().name;
      if (!parse_labels(m[2], s.labels))
        out.errors.push_back(where + "bad labels");
      if (!std::regex_match(s.value, value_re))
        out.errors.push_back(where + "bad value");
      out.samples.push_back(std::move(s));
    } else {
      out.errors.push_back(where + "neither HELP, TYPE nor a sample");
    }
  }
  return out;
}

} // namespace polar::web::test
