// The per-camera folders of a synchronised capture (client/camera_directory.h): a serial
// from a reply header must never name a path outside DIR, whatever a peer sends.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "camera_directory.h"

namespace polarctl {
namespace {

// What polard accepts as a serial (config/daemon_config.h valid_serial) is the output alphabet.
bool plain_name(const std::string &name) {
  if (name.empty() || name.size() > 64 || name.front() == '.')
    return false;
  for (char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
          c == '.'))
      return false;
  return true;
}

TEST(CameraDirectory, ValidSerialsAreKept) {
  for (const char *serial : {"211100123", "PCF12345", "cam-1_b.2", "A"})
    EXPECT_EQ(camera_directory_name(serial), serial);
  EXPECT_EQ(camera_directory_name(std::string(64, 'x')), std::string(64, 'x'));
}

TEST(CameraDirectory, HostileSerialsStayInsideDir) {
  const std::vector<std::string> hostile = {"..",        ".",         "../../etc", "/etc/passwd", "a/b",  "a\\b",
                                            "",          ".hidden",   "a\nb",      "x\0y",        "~root", "$(rm -rf)",
                                            "caf\xc3\xa9", std::string(300, '/'), "..\x2f..", " ", "C:\\x"};
  for (const auto &serial : hostile) {
    const std::string name = camera_directory_name(serial);
    EXPECT_TRUE(plain_name(name)) << "'" << serial << "' -> '" << name << "'";
    const auto joined = (std::filesystem::path("/capture") / name).lexically_normal();
    EXPECT_EQ(joined.parent_path(), std::filesystem::path("/capture")) << "'" << serial << "' -> " << joined;
  }
  EXPECT_EQ(camera_directory_name(".."), "_.");
  EXPECT_EQ(camera_directory_name("../../etc"), "_._.._etc");
  EXPECT_EQ(camera_directory_name(""), "camera");
  EXPECT_EQ(camera_directory_name(std::string(300, 'a')).size(), 64u);
}

TEST(CameraDirectory, NamesAreUniqueInOrder) {
  EXPECT_EQ(camera_directory_names({"A", "B", "A", "a/b", "a_b", "A"}),
            (std::vector<std::string>{"A", "B", "A-2", "a_b", "a_b-2", "A-3"}));
  EXPECT_EQ(camera_directory_names({"A", "A-2", "A"}), (std::vector<std::string>{"A", "A-2", "A-3"}));
  EXPECT_TRUE(camera_directory_names({}).empty());
}

} // namespace
} // namespace polarctl
