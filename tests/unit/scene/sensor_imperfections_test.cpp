// Sensor imperfections in the renderer (scene/render.h): polariser angle offsets change each
// filter's axis as the formula says, crosstalk mixes the noise-free neighbours and keeps a
// flat field flat (edges included), neither touches the truth, and off is the old renderer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "scene/render.h"
#include "scene/scene.h"

namespace polar::scene {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kW = 96, kH = 64;

std::unique_ptr<Scene> make(const std::string &name) {
  auto scene = make_scene({.name = name, .seed = 4, .sensor_width = kW, .sensor_height = kH});
  EXPECT_TRUE(scene.ok()) << scene.message();
  return scene.ok() ? std::move(scene).value() : nullptr;
}

// Filter axis over sensor pixel (sx, sy), written out independently of MosaicPhase:
// row 0 = 90 45, row 1 = 135 0; and its index among 0/45/90/135.
int filter_index(int sx, int sy) {
  static const int k[2][2] = {{2, 1}, {3, 0}};
  return k[sy & 1][sx & 1];
}

Truth hand_truth(int w, int h, float (*s0)(int, int)) {
  Truth t;
  t.region = SensorRegion{0, 0, w, h};
  t.s0.resize(w, h);
  t.aolp.resize(w, h);
  t.dolp.resize(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      t.s0.at(x, y) = s0(x, y);
      t.aolp.at(x, y) = 0.0f;
      t.dolp.at(x, y) = 0.0f;
    }
  return t;
}

TEST(PolariserOffsets, ChangeEachFiltersAxisAsTheFormulaSays) {
  auto scene = make("ramp");
  const SensorRegion region{3, 1, 60, 40}; // odd offsets: another phase
  Exposure e;
  e.imperfections.polariser_offsets_deg = {2.0f, -1.5f, 0.75f, 3.0f};
  ImageF mosaic;
  Truth truth;
  ASSERT_TRUE(render_frame(*scene, 5, region, e, mosaic, &truth).ok());
  Truth plain_truth;
  ImageF plain;
  ASSERT_TRUE(render_frame(*scene, 5, region, {}, plain, &plain_truth).ok());
  EXPECT_EQ(std::memcmp(truth.s0.data(), plain_truth.s0.data(), truth.s0.bytes()), 0) << "truth untouched";
  EXPECT_EQ(std::memcmp(truth.aolp.data(), plain_truth.aolp.data(), truth.aolp.bytes()), 0);
  double worst = 0, moved = 0;
  for (int y = 0; y < region.height; ++y)
    for (int x = 0; x < region.width; ++x) {
      const int k = filter_index(region.sensor_x(x), region.sensor_y(y));
      const double axis = (45.0 * k + e.imperfections.polariser_offsets_deg[std::size_t(k)]) * kPi / 180.0;
      const double want = std::clamp(
          0.5 * truth.s0.at(x, y) * (1.0 + truth.dolp.at(x, y) * std::cos(2.0 * (truth.aolp.at(x, y) - axis))), 0.0,
          1.0);
      worst = std::max(worst, std::fabs(mosaic.at(x, y) - want));
      moved = std::max(moved, double(std::fabs(mosaic.at(x, y) - plain.at(x, y))));
    }
  EXPECT_LT(worst, 2e-6);
  EXPECT_GT(moved, 0.01) << "3 degrees on a DoLP 0.9 ramp moves values by a few percent";
  // render_mosaic from the truth agrees.
  ImageF again;
  ASSERT_TRUE(render_mosaic(truth, e, again).ok());
  for (std::size_t i = 0; i < again.size(); ++i)
    ASSERT_NEAR(again.data()[i], mosaic.data()[i], 1e-6);
}

TEST(Crosstalk, KeepsAFlatFieldFlatEdgesIncluded) {
  const Truth flat = hand_truth(9, 7, [](int, int) { return 0.6f; });
  Exposure e;
  e.imperfections.crosstalk = 0.3f;
  ImageF mosaic;
  ASSERT_TRUE(render_mosaic(flat, e, mosaic).ok());
  for (std::size_t i = 0; i < mosaic.size(); ++i)
    ASSERT_NEAR(mosaic.data()[i], 0.3f, 1e-7) << i;
}

TEST(Crosstalk, MixesTheNoiseFreeNeighboursAsTheFormulaSays) {
  const Truth t = hand_truth(6, 5, [](int x, int y) { return 0.1f + 0.05f * float(x) + 0.3f * float((x * 7 + y * 3) % 4 == 0); });
  const float c = 0.2f;
  Exposure e;
  e.imperfections.crosstalk = c;
  ImageF mosaic;
  ASSERT_TRUE(render_mosaic(t, e, mosaic).ok());
  auto v = [&](int x, int y) { return 0.5 * t.s0.at(x, y); }; // DoLP 0: every filter sees S0 / 2
  // Inside: (1 - c) v + c/4 * the 4 neighbours.
  EXPECT_NEAR(mosaic.at(2, 2), (1 - c) * v(2, 2) + c / 4 * (v(1, 2) + v(3, 2) + v(2, 1) + v(2, 3)), 1e-6);
  // Edge (3 neighbours) and corner (2): the mean of those that exist.
  EXPECT_NEAR(mosaic.at(0, 2), (1 - c) * v(0, 2) + c / 3 * (v(1, 2) + v(0, 1) + v(0, 3)), 1e-6);
  EXPECT_NEAR(mosaic.at(5, 4), (1 - c) * v(5, 4) + c / 2 * (v(4, 4) + v(5, 3)), 1e-6);
}

TEST(Crosstalk, AppliesBeforeNoiseAndClampingAndNeverToTheTruth) {
  auto scene = make("texture");
  const SensorRegion region{0, 0, kW, kH};
  Exposure e;
  e.imperfections.crosstalk = 0.25f;
  e.noise = NoiseModel{};
  ImageF mosaic;
  Truth truth;
  ASSERT_TRUE(render_frame(*scene, 2, region, e, mosaic, &truth, 3).ok());
  Truth plain_truth;
  ASSERT_TRUE(render_truth(*scene, 2, region, plain_truth).ok());
  EXPECT_EQ(std::memcmp(truth.s0.data(), plain_truth.s0.data(), truth.s0.bytes()), 0);
  // Same as mixing the noiseless crosstalk render and adding noise at that level: compare
  // with render_mosaic from the truth (the same noise keys), to the precision of its trig.
  ImageF from_truth;
  ASSERT_TRUE(render_mosaic(truth, e, from_truth).ok());
  for (std::size_t i = 0; i < mosaic.size(); ++i)
    ASSERT_NEAR(mosaic.data()[i], from_truth.data()[i], 2e-6) << i;
  // And crosstalk blurs: the mean absolute difference between horizontal neighbours drops.
  ImageF sharp;
  Exposure noiseless;
  ASSERT_TRUE(render_frame(*scene, 2, region, noiseless, sharp).ok());
  noiseless.imperfections.crosstalk = 0.25f;
  ImageF mixed;
  ASSERT_TRUE(render_frame(*scene, 2, region, noiseless, mixed, nullptr, 2).ok());
  auto roughness = [](const ImageF &m) {
    double sum = 0;
    for (int y = 0; y < m.height(); ++y)
      for (int x = 2; x < m.width(); ++x)
        sum += std::fabs(m.at(x, y) - m.at(x - 2, y)); // same filter two columns apart
    return sum;
  };
  EXPECT_LT(roughness(mixed), 0.9 * roughness(sharp));
}

TEST(SensorImperfections, OffIsTheRendererBitForBit) {
  for (const char *name : {"spheres", "texture", "ramp"}) {
    auto scene = make(name);
    const SensorRegion region{1, 0, 50, 30, true, false};
    Exposure plain;
    plain.noise = NoiseModel{};
    Exposure zero = plain;
    zero.imperfections = SensorImperfections{{0.0f, 0.0f, 0.0f, 0.0f}, 0.0f};
    EXPECT_TRUE(zero.imperfections.perfect());
    ImageF a, b;
    ASSERT_TRUE(render_frame(*scene, 7, region, plain, a).ok());
    ASSERT_TRUE(render_frame(*scene, 7, region, zero, b).ok());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.bytes()), 0) << name;
    // An offset on one filter leaves the other three filters' pixels exactly as they were.
    Exposure one = plain;
    one.imperfections.polariser_offsets_deg = {0.0f, 0.0f, 2.0f, 0.0f};
    EXPECT_FALSE(one.imperfections.perfect());
    ImageF c;
    ASSERT_TRUE(render_frame(*scene, 7, region, one, c).ok());
    for (int y = 0; y < region.height; ++y)
      for (int x = 0; x < region.width; ++x)
        if (filter_index(region.sensor_x(x), region.sensor_y(y)) != 2) {
          ASSERT_EQ(c.at(x, y), a.at(x, y)) << name << " " << x << "," << y;
        }
  }
}

TEST(SensorImperfections, BadValuesAreRefusedWithTheAcceptedRange) {
  auto scene = make("ramp");
  ImageF mosaic;
  Exposure e;
  e.imperfections.crosstalk = 0.5f;
  Status st = render_frame(*scene, 0, SensorRegion::full(kW, kH), e, mosaic);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("crosstalk"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("[0, 0.5)"), std::string::npos) << st.message();
  e.imperfections.crosstalk = 0.0f;
  e.imperfections.polariser_offsets_deg[1] = NAN;
  st = render_frame(*scene, 0, SensorRegion::full(kW, kH), e, mosaic);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("45 degree filter"), std::string::npos) << st.message();
  e.imperfections.polariser_offsets_deg[1] = 46.0f;
  EXPECT_FALSE(render_frame(*scene, 0, SensorRegion::full(kW, kH), e, mosaic).ok());
}

TEST(SensorImperfections, ParsesFourCommaSeparatedOffsets) {
  auto ok = parse_polariser_offsets_deg("0.5,-0.3,0,2e-1");
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(*ok, (std::array<float, 4>{0.5f, -0.3f, 0.0f, 0.2f}));
  for (const char *bad : {"", "1,2,3", "1,2,3,4,5", "1,,3,4", "a,0,0,0", "0,0,0,46", "0,0,0,nan", "0,0,0,inf"}) {
    auto r = parse_polariser_offsets_deg(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find("4 comma-separated numbers of degrees in [-45, 45]"), std::string::npos) << r.message();
  }
}

} // namespace
} // namespace polar::scene
