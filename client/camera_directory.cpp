#include "camera_directory.h"

#include <set>

namespace polarctl {

std::string camera_directory_name(std::string_view serial) {
  constexpr std::size_t kMaxLength = 64;
  std::string name;
  for (char c : serial.substr(0, kMaxLength)) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                      c == '_' || c == '.';
    name += safe ? c : '_';
  }
  if (name.empty())
    return "camera";
  if (name.front() == '.')
    name.front() = '_';
  return name;
}

std::vector<std::string> camera_directory_names(const std::vector<std::string> &serials) {
  std::vector<std::string> names;
  std::set<std::string> taken;
  for (const auto &serial : serials) {
    const std::string base = camera_directory_name(serial);
    std::string name = base;
    for (int n = 2; taken.count(name); ++n)
      name = base + "-" + std::to_string(n);
    taken.insert(name);
    names.push_back(name);
  }
  return names;
}

} // namespace polarctl
