// The shipped unit passes `systemd-analyze verify` with ExecStart pointing at the built
// polard (the installed path is substituted at install time).
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <unistd.h>

#include "child_process.h"

namespace polar {
namespace {

namespace fs = std::filesystem;

TEST(SystemdUnit, VerifiesWithSystemdAnalyze) {
  if (!fs::exists("/usr/bin/systemd-analyze"))
    GTEST_SKIP() << "systemd-analyze not installed (Debian package systemd)";
  std::ifstream in(std::string(POLAR_SOURCE_DIR) + "/systemd/polard@.service");
  ASSERT_TRUE(in) << "systemd/polard@.service missing";
  std::stringstream text;
  text << in.rdbuf();
  std::string unit = text.str();
  const std::string placeholder = "@POLARD_BINARY@";
  for (auto at = unit.find(placeholder); at != std::string::npos; at = unit.find(placeholder, at))
    unit.replace(at, placeholder.size(), test::binary("daemon/polard"));
  EXPECT_NE(unit.find("Type=notify"), std::string::npos);
  EXPECT_NE(unit.find("WatchdogSec="), std::string::npos);
  EXPECT_NE(unit.find("CAP_NET_RAW"), std::string::npos);
  EXPECT_EQ(unit.find("PrivateDevices=yes"), std::string::npos) << "USB3 Vision needs /dev/bus/usb";

  const fs::path dir = fs::temp_directory_path() / ("polard-unit-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / "polard@test123.service";
  std::ofstream(path) << unit;
  auto r = test::run_command({"/usr/bin/systemd-analyze", "verify", "--man=no", path.string()});
  fs::remove_all(dir);
  // verify prints nothing for a clean unit; any line about our unit is a finding.
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out.find("polard@test123.service"), std::string::npos) << r.out;
}

} // namespace
} // namespace polar
