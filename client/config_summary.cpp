#include "config_summary.h"

#include <algorithm>
#include <cctype>

namespace polarctl {

std::string plane_names(const google::protobuf::RepeatedField<int> &planes) {
  std::string out;
  for (const int k : planes) {
    std::string name = polar::v1::PlaneKind_Name(polar::v1::PlaneKind(k));
    if (name.starts_with("PLANE_KIND_"))
      name = name.substr(11);
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    out += (out.empty() ? "" : ", ") + name;
  }
  return out.empty() ? std::string("none") : out;
}

std::string config_value(const polar::v1::ConfigSummary &c, const std::string &section, const std::string &key) {
  for (const auto &e : c.entries())
    if (e.section() == section && e.key() == key)
      return e.value();
  return {};
}

} // namespace polarctl
