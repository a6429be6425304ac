#include "core/mosaic_phase.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace polar {
namespace {

using enum FilterAngle;

// The IMX250MZR's own pattern at even sensor coordinates (row 0: 90 45, row 1: 135 0).
FilterAngle sensor_filter(int sx, int sy) {
  static const FilterAngle layout[2][2] = {{Deg90, Deg45}, {Deg135, Deg0}};
  return layout[sy & 1][sx & 1];
}

TEST(MosaicPhase, SensorPhaseMatchesTheImx250mzrLayout) {
  const MosaicPhase p{};
  EXPECT_EQ(p.filter_at(0, 0), Deg90);
  EXPECT_EQ(p.filter_at(1, 0), Deg45);
  EXPECT_EQ(p.filter_at(0, 1), Deg135);
  EXPECT_EQ(p.filter_at(1, 1), Deg0);
}

TEST(MosaicPhase, AllFourPhasesMatchTheShiftedSensorLayout) {
  const FilterAngle expected[2][2][2][2] = {
      // dy = 0
      {{{Deg90, Deg45}, {Deg135, Deg0}},   // dx = 0
       {{Deg45, Deg90}, {Deg0, Deg135}}},  // dx = 1
      // dy = 1
      {{{Deg135, Deg0}, {Deg90, Deg45}},   // dx = 0
       {{Deg0, Deg135}, {Deg45, Deg90}}}}; // dx = 1
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const MosaicPhase p{std::uint8_t(dx), std::uint8_t(dy)};
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x)
          EXPECT_EQ(p.filter_at(x, y), expected[dy][dx][y][x]) << "phase " << dx << "," << dy << " at " << x
                                                               << "," << y;
      // 2-periodic over a larger area, and equal to the sensor at (x+dx, y+dy).
      for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 6; ++x)
          EXPECT_EQ(p.filter_at(x, y), sensor_filter(x + dx, y + dy));
    }
}

TEST(MosaicPhase, EveryCellHoldsAllFourFilters) {
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const MosaicPhase p{std::uint8_t(dx), std::uint8_t(dy)};
      std::set<FilterAngle> seen;
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x)
          seen.insert(p.filter_at(x, y));
      EXPECT_EQ(seen.size(), 4u);
      for (FilterAngle a : {Deg0, Deg45, Deg90, Deg135}) {
        int x = -1, y = -1;
        p.position_of(a, x, y);
        EXPECT_EQ(p.filter_at(x, y), a);
      }
    }
}

TEST(MosaicPhase, FilterAngleRadians) {
  EXPECT_FLOAT_EQ(filter_angle_radians(Deg0), 0.f);
  EXPECT_FLOAT_EQ(filter_angle_radians(Deg45), 0.78539816f);
  EXPECT_FLOAT_EQ(filter_angle_radians(Deg90), 1.5707963f);
  EXPECT_FLOAT_EQ(filter_angle_radians(Deg135), 2.3561945f);
}

TEST(MosaicPhase, NameDescribesTheTopLeftCell) {
  EXPECT_EQ((MosaicPhase{0, 0}).name(), "90-45/135-0");
  EXPECT_EQ((MosaicPhase{1, 0}).name(), "45-90/0-135");
  EXPECT_EQ((MosaicPhase{0, 1}).name(), "135-0/90-45");
  EXPECT_EQ((MosaicPhase{1, 1}).name(), "0-135/45-90");
}

TEST(MosaicPhase, ParseRoundTripsNamesAndNumericForm) {
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const MosaicPhase p{std::uint8_t(dx), std::uint8_t(dy)};
      auto by_name = MosaicPhase::parse(p.name());
      ASSERT_TRUE(by_name.ok()) << by_name.message();
      EXPECT_EQ(*by_name, p);
      auto numeric = MosaicPhase::parse(std::to_string(dx) + "," + std::to_string(dy));
      ASSERT_TRUE(numeric.ok()) << numeric.message();
      EXPECT_EQ(*numeric, p);
    }
}

TEST(MosaicPhase, ParseErrorsNameTheValueAndTheAcceptedForms) {
  for (const std::string bad : {"", "90-45/0-135", "2,0", "0,2", "1", "0, 1", "90-45/135-0 ", "x"}) {
    auto r = MosaicPhase::parse(bad);
    ASSERT_FALSE(r.ok()) << "'" << bad << "' parsed";
    EXPECT_NE(r.message().find("'" + bad + "'"), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("90-45/135-0"), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("dx,dy"), std::string::npos) << r.message();
  }
}

// Renders the filters a camera would deliver for a read-out window: delivered (x, y) sees
// sensor column offset_x + x (or offset_x + width - 1 - x when ReverseX), likewise rows.
FilterAngle delivered_filter(int offset_x, int offset_y, int width, int height, bool reverse_x, bool reverse_y,
                             int x, int y) {
  const int sx = reverse_x ? offset_x + width - 1 - x : offset_x + x;
  const int sy = reverse_y ? offset_y + height - 1 - y : offset_y + y;
  return sensor_filter(sx, sy);
}

TEST(MosaicPhase, ForRegionExamples) {
  // Rendered at sensor offset (1,0): the first delivered pixel is sensor column 1 = 45°.
  EXPECT_EQ(MosaicPhase::for_region(1, 0, 8, 8).filter_at(0, 0), Deg45);
  EXPECT_EQ(MosaicPhase::for_region(0, 1, 8, 8).filter_at(0, 0), Deg135);
  EXPECT_EQ(MosaicPhase::for_region(1, 1, 8, 8).filter_at(0, 0), Deg0);
  EXPECT_EQ(MosaicPhase::for_region(2, 4, 8, 8), (MosaicPhase{0, 0}));
  // ReverseX of a width-4 window at offset 0 delivers sensor column 3 first: 45°.
  EXPECT_EQ(MosaicPhase::for_region(0, 0, 4, 4, true, false).filter_at(0, 0), Deg45);
  // An odd width reversed ends on an even column: the phase is unchanged.
  EXPECT_EQ(MosaicPhase::for_region(0, 0, 5, 4, true, false), (MosaicPhase{0, 0}));
  EXPECT_EQ(MosaicPhase::for_region(0, 0, 4, 6, false, true).filter_at(0, 0), Deg135);
  EXPECT_EQ(MosaicPhase::for_region(0, 0, 4, 6, true, true).filter_at(0, 0), Deg0);
}

TEST(MosaicPhase, ForRegionMatchesARenderedWindowForAllOffsetsAndReversals) {
  for (int ox = 0; ox < 4; ++ox)
    for (int oy = 0; oy < 4; ++oy)
      for (int w : {1, 2, 3, 4, 7, 8})
        for (int h : {1, 2, 5, 6})
          for (bool rx : {false, true})
            for (bool ry : {false, true}) {
              const MosaicPhase p = MosaicPhase::for_region(ox, oy, w, h, rx, ry);
              for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                  ASSERT_EQ(p.filter_at(x, y), delivered_filter(ox, oy, w, h, rx, ry, x, y))
                      << "offset " << ox << "," << oy << " size " << w << "x" << h << " reverse " << rx << ","
                      << ry << " at " << x << "," << y;
            }
}

TEST(MosaicPhase, ShiftedMatchesTheSubImage) {
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const MosaicPhase p{std::uint8_t(dx), std::uint8_t(dy)};
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const MosaicPhase q = p.shifted(sx, sy);
          for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 3; ++x)
              EXPECT_EQ(q.filter_at(x, y), p.filter_at(x + sx, y + sy));
        }
    }
}

TEST(MosaicPhase, ShiftedComposes) {
  const MosaicPhase p{1, 0};
  EXPECT_EQ(p.shifted(1, 2).shifted(3, 1), p.shifted(4, 3));
  EXPECT_EQ(p.shifted(1, 1).shifted(1, 1), p);
  EXPECT_EQ(p.shifted(0, 0), p);
  // A crop of a window is the window at the summed offset.
  const MosaicPhase window = MosaicPhase::for_region(3, 2, 100, 100);
  EXPECT_EQ(window.shifted(5, 1), MosaicPhase::for_region(3 + 5, 2 + 1, 50, 50));
}

} // namespace
} // namespace polar
