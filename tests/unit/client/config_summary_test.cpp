// What polarctl reads from a status reply's ConfigSummary (client/config_summary.h).
#include <gtest/gtest.h>

#include "config_summary.h"

namespace polarctl {
namespace {

TEST(ConfigSummary, PlaneNamesInConfigSpelling) {
  polar::v1::ConfigSummary c;
  EXPECT_EQ(plane_names(c.planes()), "none");
  c.add_planes(polar::v1::PLANE_KIND_INTENSITY);
  EXPECT_EQ(plane_names(c.planes()), "intensity");
  c.add_planes(polar::v1::PLANE_KIND_AOLP);
  c.add_planes(polar::v1::PLANE_KIND_S1);
  c.add_planes(polar::v1::PLANE_KIND_RAW);
  EXPECT_EQ(plane_names(c.planes()), "intensity, aolp, s1, raw");
}

TEST(ConfigSummary, PlaneKindsByConfigName) {
  for (const char *name : {"intensity", "aolp", "dolp", "s1", "s2", "raw"}) {
    auto kind = plane_kind_named(name);
    ASSERT_TRUE(kind.has_value()) << name;
    EXPECT_EQ(plane_name(*kind), name);
  }
  EXPECT_EQ(plane_kind_named("intensity"), polar::v1::PLANE_KIND_INTENSITY);
  for (const char *name : {"", "unspecified", "s0", "phase", "Intensity", "PLANE_KIND_AOLP", "dolp "})
    EXPECT_FALSE(plane_kind_named(name).has_value()) << "'" << name << "'";
}

TEST(ConfigSummary, ConfigValuesBySectionAndKey) {
  polar::v1::ConfigSummary c;
  auto add = [&](const char *section, const char *key, const char *value) {
    auto *e = c.add_entries();
    e->set_section(section);
    e->set_key(key);
    e->set_value(value);
  };
  add("camera", "serial", "PC-1");
  add("publish", "serial", "not this one");
  add("publish", "planes", "intensity,raw");
  EXPECT_EQ(config_value(c, "camera", "serial"), "PC-1");
  EXPECT_EQ(config_value(c, "publish", "serial"), "not this one");
  EXPECT_EQ(config_value(c, "publish", "planes"), "intensity,raw");
  EXPECT_EQ(config_value(c, "camera", "planes"), "");
  EXPECT_EQ(config_value(c, "nowhere", "serial"), "");
}

} // namespace
} // namespace polarctl
