#include "config_summary.h"

#include <algorithm>
#include <cctype>

namespace polarctl {

std::string plane_name(polar::v1::PlaneKind kind) {
  std::string name = polar::v1::PlaneKind_Name(kind);
  if (name.starts_with("PLANE_KIND_"))
    name = name.substr(11);
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return name;
}

std::optional<polar::v1::PlaneKind> plane_kind_named(std::string_view name) {
  for (int k = polar::v1::PlaneKind_MIN; k <= polar::v1::PlaneKind_MAX; ++k)
    if (k != polar::v1::PLANE_KIND_UNSPECIFIED && polar::v1::PlaneKind_IsValid(k) &&
        plane_name(polar::v1::PlaneKind(k)) == name)
      return polar::v1::PlaneKind(k);
  return std::nullopt;
}

std::string plane_names(const google::protobuf::RepeatedField<int> &planes) {
  std::string out;
  for (const int k : planes)
    out += (out.empty() ? "" : ", ") + plane_name(polar::v1::PlaneKind(k));
  return out.empty() ? std::string("none") : out;
}

std::string config_value(const polar::v1::ConfigSummary &c, const std::string &section, const std::string &key) {
  for (const auto &e : c.entries())
    if (e.section() == section && e.key() == key)
      return e.value();
  return {};
}

} // namespace polarctl
